extends: [_base, _stage_scratch, _task_pouring, _model_hpt]
description: "HPT baseline on LocoMan data (Pouring, bimanual)"
