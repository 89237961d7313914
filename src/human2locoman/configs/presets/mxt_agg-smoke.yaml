extends: [_base, _stage_scratch, _smoke, _model_mxt_agg, _tiny_mxt]
description: "Tiny MXT-Agg on LocoMan data, seconds (tests and demos)"
