extends: [_base, _stage_scratch, _task_shoe_rack_bimanual, _model_hpt]
description: "HPT baseline on LocoMan data (Shoe Rack Organization, bimanual)"
