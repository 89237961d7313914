extends: [_base, _stage_finetune, _task_toy_collection, _model_mxt]
description: "MXT finetuning on LocoMan data from a pretrained trunk (Toy Collection (unimanual and bimanual))"
