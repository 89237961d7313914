# A tiny MXT (hidden 32, 2 + 2 trunk layers) for the smoke presets; same structure as the paper's.
model:
  config:
    hidden_dim: 32
    trunk_encoder_layers: 2
    trunk_decoder_layers: 2
    trunk_feedforward_dim: 64
    trunk_heads: 4
    tokenizer_heads: 2
    tokenizer_head_dim: 16
    image_tokens: {main: 4, wrist: 2}
    proprio_tokens: {body: 2, eef: 2, eef_to_body: 2, gripper: 2}
    proprio_mlp_widths: [32]
    proprio_feature_tokens: 2
    detokenizer_tokens: 2
    detokenizer_heads: 2
    detokenizer_head_dim: 16
