extends: [_base, _stage_finetune, _task_shoe_rack_unimanual, _model_mxt]
description: "MXT finetuning on LocoMan data from a pretrained trunk (Shoe Rack Organization, unimanual)"
