extends: [_base, _stage_scratch, _task_pouring, _model_mxt_agg]
description: "MXT-Agg ablation on LocoMan data (Pouring, bimanual)"
