extends: [_base, _stage_scratch, _quick, _model_hpt, _quick_hpt]
description: "HPT on LocoMan data, CPU scale (frozen small CNN, 4 blocks)"
