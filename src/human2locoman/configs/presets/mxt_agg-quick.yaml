extends: [_base, _stage_scratch, _quick, _model_mxt_agg, _quick_mxt]
description: "MXT-Agg on LocoMan data, CPU scale (small CNN, 2 + 2 trunk)"
