extends: [_base, _stage_pretrain, _quick, _model_mxt]
description: "MXT, pretrain stage, paper model at small images: minutes on a 2-core CPU"
