# HPT at the CPU scale: its frozen encoder is the small CNN (random, as the ResNet-18 is without a local
# weights file), 4 trunk blocks.
model:
  config: {backbone: conv, backbone_norm: group, trunk_blocks: 4}
