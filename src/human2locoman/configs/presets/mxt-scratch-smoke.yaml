extends: [_base, _stage_scratch, _smoke, _model_mxt, _tiny_mxt]
description: "Tiny MXT, scratch stage, seconds on a laptop (tests and demos)"
