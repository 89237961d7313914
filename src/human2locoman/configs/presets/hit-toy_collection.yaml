extends: [_base, _stage_scratch, _task_toy_collection, _model_hit]
description: "HIT baseline on LocoMan data (Toy Collection (unimanual and bimanual))"
