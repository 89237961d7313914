extends: [_base, _stage_finetune, _task_scooping, _model_mxt]
description: "MXT finetuning on LocoMan data from a pretrained trunk (Scooping, unimanual)"
