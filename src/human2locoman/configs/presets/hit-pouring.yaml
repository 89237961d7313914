extends: [_base, _stage_scratch, _task_pouring, _model_hit]
description: "HIT baseline on LocoMan data (Pouring, bimanual)"
