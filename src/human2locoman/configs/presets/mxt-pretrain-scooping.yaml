extends: [_base, _stage_pretrain, _task_scooping, _model_mxt]
description: "MXT pretraining on human data (Scooping, unimanual)"
trunk_dropout: 0.5  # paper appendix: 0.5 for scooping pretraining
