# HIT at the CPU scale: the small CNN and a 2 + 2 stack, like MXT's CPU scale.
model:
  config: {backbone: conv, backbone_norm: group, encoder_layers: 2, decoder_layers: 2}
