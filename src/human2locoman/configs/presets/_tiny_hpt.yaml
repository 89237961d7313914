# A tiny HPT (hidden 32, 2 trunk blocks) for the smoke presets.
model:
  config:
    hidden_dim: 32
    trunk_blocks: 2
    trunk_feedforward_dim: 64
    trunk_heads: 4
    stem_mlp_widths: [32]
    image_tokens: 4
    state_tokens: 4
    state_feature_tokens: 2
    stem_heads: 2
    stem_head_dim: 16
    head_heads: 2
    head_head_dim: 16
