extends: [_base, _stage_scratch, _task_toy_collection, _model_mxt]
description: "MXT trained on LocoMan data only (Toy Collection (unimanual and bimanual))"
