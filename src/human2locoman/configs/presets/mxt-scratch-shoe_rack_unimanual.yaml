extends: [_base, _stage_scratch, _task_shoe_rack_unimanual, _model_mxt]
description: "MXT trained on LocoMan data only (Shoe Rack Organization, unimanual)"
