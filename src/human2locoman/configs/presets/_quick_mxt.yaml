# MXT at the CPU scale: the paper's structure (per-modality tokenizers, encoder-decoder trunk,
# per-action-modality detokenizers, masks) with a small CNN per view, fewer tokens and a 2 + 2 trunk.
model:
  config:
    backbone: conv
    backbone_norm: group
    trunk_encoder_layers: 2
    trunk_decoder_layers: 2
    trunk_heads: 8
    image_tokens: {main: 8, wrist: 8}
    proprio_tokens: {body: 2, eef: 2, eef_to_body: 2, gripper: 2}
    proprio_feature_tokens: 2
    detokenizer_tokens: 4
