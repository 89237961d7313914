extends: [_base, _stage_scratch, _task_scooping, _model_hit]
description: "HIT baseline on LocoMan data (Scooping, unimanual)"
