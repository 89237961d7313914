extends: [_base, _stage_pretrain, _task_pouring, _model_mxt]
description: "MXT pretraining on human data (Pouring, bimanual)"
