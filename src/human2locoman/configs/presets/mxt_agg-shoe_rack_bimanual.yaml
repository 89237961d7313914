extends: [_base, _stage_scratch, _task_shoe_rack_bimanual, _model_mxt_agg]
description: "MXT-Agg ablation on LocoMan data (Shoe Rack Organization, bimanual)"
