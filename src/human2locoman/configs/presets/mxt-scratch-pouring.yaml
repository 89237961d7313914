extends: [_base, _stage_scratch, _task_pouring, _model_mxt]
description: "MXT trained on LocoMan data only (Pouring, bimanual)"
