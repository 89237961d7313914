extends: [_base, _stage_scratch, _quick, _model_mxt]
description: "MXT, scratch stage, paper model at small images: minutes on a 2-core CPU"
