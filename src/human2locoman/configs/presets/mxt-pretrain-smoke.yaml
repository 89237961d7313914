extends: [_base, _stage_pretrain, _smoke, _model_mxt, _tiny_mxt]
description: "Tiny MXT, pretrain stage, seconds on a laptop (tests and demos)"
