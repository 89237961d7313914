extends: [_base, _stage_pretrain, _task_shoe_rack_bimanual, _model_mxt]
description: "MXT pretraining on human data (Shoe Rack Organization, bimanual)"
