extends: [_base, _stage_scratch, _task_scooping, _model_hpt]
description: "HPT baseline on LocoMan data (Scooping, unimanual)"
