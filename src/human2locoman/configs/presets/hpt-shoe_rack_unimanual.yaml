extends: [_base, _stage_scratch, _task_shoe_rack_unimanual, _model_hpt]
description: "HPT baseline on LocoMan data (Shoe Rack Organization, unimanual)"
