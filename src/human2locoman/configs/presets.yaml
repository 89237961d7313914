# The training presets that are one model x one family, generated from the building blocks in presets/:
# preset `<model>-<family>` extends [_base, _stage_<stage>, <the family's block>, _model_<policy>], then, for a
# family with a `scale`, `<scale>_<the model's scale>` (the model's CPU or tiny size), and adds its `own` keys.
# Its description is the model's `describe` text of the family's kind, then ` (<title>)` where the family has one.
# A file presets/<name>.yaml is a preset too, and wins over a generated one of the same name.
models:
  hit:
    policy: hit
    stage: scratch
    describe:
      paper: HIT baseline on LocoMan data
      quick: "HIT on LocoMan data, CPU scale (small CNN, 2 + 2 stack): minutes on a 2-core CPU"
      smoke: Tiny HIT on LocoMan data, seconds (tests and demos)
  hpt:
    policy: hpt
    stage: scratch
    describe:
      paper: HPT baseline on LocoMan data
      quick: HPT on LocoMan data, CPU scale (frozen small CNN, 4 blocks)
      smoke: Tiny HPT on LocoMan data, seconds (tests and demos)
  mxt-finetune:
    policy: mxt
    stage: finetune
    describe:
      paper: MXT finetuning on LocoMan data from a pretrained trunk
      quick: "MXT, finetune stage, CPU scale (small CNN, 2 + 2 trunk): minutes on a 2-core CPU"
      smoke: Tiny MXT, finetune stage, seconds on a laptop (tests and demos)
  mxt-pretrain:
    policy: mxt
    stage: pretrain
    describe:
      paper: MXT pretraining on human data
      quick: "MXT, pretrain stage, CPU scale (small CNN, 2 + 2 trunk): minutes on a 2-core CPU"
      smoke: Tiny MXT, pretrain stage, seconds on a laptop (tests and demos)
  mxt-scratch:
    policy: mxt
    stage: scratch
    describe:
      paper: MXT trained on LocoMan data only
      quick: "MXT, scratch stage, CPU scale (small CNN, 2 + 2 trunk): minutes on a 2-core CPU"
      smoke: Tiny MXT, scratch stage, seconds on a laptop (tests and demos)
  mxt_agg:
    policy: mxt_agg
    scale: mxt  # MXT's CPU and tiny sizes
    stage: scratch
    describe:
      paper: MXT-Agg ablation on LocoMan data
      quick: MXT-Agg on LocoMan data, CPU scale (small CNN, 2 + 2 trunk)
      smoke: Tiny MXT-Agg on LocoMan data, seconds (tests and demos)
families:
  pouring: {block: _task_pouring, describe: paper, title: "Pouring, bimanual"}
  scooping: {block: _task_scooping, describe: paper, title: "Scooping, unimanual"}
  shoe_rack_bimanual: {block: _task_shoe_rack_bimanual, describe: paper, title: "Shoe Rack Organization, bimanual"}
  shoe_rack_unimanual: {block: _task_shoe_rack_unimanual, describe: paper, title: "Shoe Rack Organization, unimanual"}
  toy_collection: {block: _task_toy_collection, describe: paper, title: "Toy Collection (unimanual and bimanual)"}
  quick: {block: _quick, describe: quick, scale: _quick}
  smoke: {block: _smoke, describe: smoke, scale: _tiny}
own:
  mxt-pretrain-scooping: {trunk_dropout: 0.5}  # paper appendix: 0.5 for scooping pretraining
