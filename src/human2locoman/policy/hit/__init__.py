"""HIT baseline: the Humanoid Imitation Transformer (Fu et al. 2024) in this framework."""
