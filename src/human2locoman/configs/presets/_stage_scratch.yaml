# Training on LocoMan data from random weights: lr 5e-5, trunk dropout 0.1.
optimizer: {lr: 5.0e-5}
trunk_dropout: 0.1
embodiments: [locoman]
