# Pretraining on human data (all human embodiments found in the data): lr 1e-4, trunk dropout 0.4.
optimizer: {lr: 1.0e-4}
trunk_dropout: 0.4
embodiments: [human]
