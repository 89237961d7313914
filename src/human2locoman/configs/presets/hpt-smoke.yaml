extends: [_base, _stage_scratch, _smoke, _model_hpt, _tiny_hpt]
description: "Tiny HPT on LocoMan data, seconds (tests and demos)"
