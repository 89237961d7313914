extends: [_base, _stage_scratch, _task_scooping, _model_mxt_agg]
description: "MXT-Agg ablation on LocoMan data (Scooping, unimanual)"
