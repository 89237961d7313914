extends: [_base, _stage_scratch, _task_scooping, _model_mxt]
description: "MXT trained on LocoMan data only (Scooping, unimanual)"
