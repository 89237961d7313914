# Finetuning on LocoMan data from a pretrained trunk (`--init CHECKPOINT`): lr 5e-5, trunk dropout 0.1.
optimizer: {lr: 5.0e-5}
trunk_dropout: 0.1
embodiments: [locoman]
init: {mode: trunk}
