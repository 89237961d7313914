extends: [_base, _stage_scratch, _quick, _model_hit]
description: "HIT on LocoMan data, paper model at small images: minutes on a 2-core CPU"
