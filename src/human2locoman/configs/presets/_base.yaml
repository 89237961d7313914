# Defaults shared by every preset (paper appendix, Table MXT: AdamW, constant lr, weight decay 1e-4).
# A preset file lists its building blocks in `extends` (merged in order) and may override any key.
description: ""
model: {name: mxt, config: {}}
optimizer: {lr: 5.0e-5, weight_decay: 1.0e-4, grad_clip: null}
trunk_dropout: 0.1
cotrain: false
seed: 0
eval_every: 1000
eval_batches: 8
checkpoint_every: 1000
log_every: 50
precision: fp32
channels_last: false
device: auto
num_workers: 2
