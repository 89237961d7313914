# HIT (paper Table HIT): AdamW lr 2e-5, constant; trained on LocoMan data only.
model: {name: hit}
optimizer: {lr: 2.0e-5}
