extends: [_base, _stage_scratch, _quick, _model_hit, _quick_hit]
description: "HIT on LocoMan data, CPU scale (small CNN, 2 + 2 stack): minutes on a 2-core CPU"
