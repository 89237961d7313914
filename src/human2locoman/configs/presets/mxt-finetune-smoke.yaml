extends: [_base, _stage_finetune, _smoke, _model_mxt, _tiny_mxt]
description: "Tiny MXT, finetune stage, seconds on a laptop (tests and demos)"
