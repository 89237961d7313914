# HIT at the CPU scale: the small CNN and a 2 + 2 stack, like MXT's CPU scale, and 8 image tokens per view
# (feature maps average-pooled to 2 x 4, as MXT's `image_tokens: 8`): with every feature-map position a token
# (240 at 60x160 + 60x80) a step cost seconds on 2 cores (benchmarks/RESULTS.md).
model:
  config: {backbone: conv, backbone_norm: group, encoder_layers: 2, decoder_layers: 2, token_grid: [2, 4]}
