extends: [_base, _stage_scratch, _task_toy_collection, _model_mxt_agg]
description: "MXT-Agg ablation on LocoMan data (Toy Collection (unimanual and bimanual))"
