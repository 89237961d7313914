extends: [_base, _stage_scratch, _smoke, _model_hit, _tiny_hit]
description: "Tiny HIT on LocoMan data, seconds (tests and demos)"
