extends: [_base, _stage_finetune, _quick, _model_mxt, _quick_mxt]
description: "MXT, finetune stage, CPU scale (small CNN, 2 + 2 trunk): minutes on a 2-core CPU"
