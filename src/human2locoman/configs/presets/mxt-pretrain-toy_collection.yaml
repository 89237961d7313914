extends: [_base, _stage_pretrain, _task_toy_collection, _model_mxt]
description: "MXT pretraining on human data (Toy Collection (unimanual and bimanual))"
