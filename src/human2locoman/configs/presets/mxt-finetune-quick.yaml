extends: [_base, _stage_finetune, _quick, _model_mxt]
description: "MXT, finetune stage, paper model at small images: minutes on a 2-core CPU"
