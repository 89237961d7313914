# A tiny HIT (hidden 32, 1 + 1 blocks) for the smoke presets.
model:
  config: {hidden_dim: 32, encoder_layers: 1, decoder_layers: 1, heads: 4, feedforward_dim: 64}
