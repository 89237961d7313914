extends: [_base, _stage_pretrain, _task_shoe_rack_unimanual, _model_mxt]
description: "MXT pretraining on human data (Shoe Rack Organization, unimanual)"
