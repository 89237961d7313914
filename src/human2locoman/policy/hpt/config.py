"""HPT hyperparameters: the paper's Table HPT (stems, trunk, action head)."""

from __future__ import annotations

from dataclasses import dataclass

from human2locoman.errors import ConfigError
from human2locoman.policy.base import PolicyConfig, require_dropout, require_positive


@dataclass
class HPTConfig(PolicyConfig):
    """HPT: frozen ResNet-18 features -> per-embodiment stems -> 16-block trunk -> one action head.

    The stems' cross-attention (8 heads x 64) follows HPT's released defaults; the paper gives only
    the head's. ``frozen_backbone_seed`` seeds the frozen encoder when no ``pretrained_backbone`` is
    given, so every HPT built with that seed (pretraining and finetuning) sees the same features.
    """

    hidden_dim: int = 128
    trunk_blocks: int = 16
    trunk_feedforward_dim: int = 256
    trunk_heads: int = 8
    trunk_dropout: float = 0.1
    stem_mlp_widths: tuple[int, ...] = (128,)
    image_tokens: int = 16
    state_tokens: int = 16
    state_feature_tokens: int = 4
    stem_heads: int = 8
    stem_head_dim: int = 64
    stem_dropout: float = 0.1
    head_heads: int = 8
    head_head_dim: int = 64
    head_dropout: float = 0.1
    frozen_backbone_seed: int = 0

    def __post_init__(self) -> None:
        super().__post_init__()
        require_positive(
            self,
            "hidden_dim",
            "trunk_blocks",
            "trunk_feedforward_dim",
            "trunk_heads",
            "image_tokens",
            "state_tokens",
            "state_feature_tokens",
            "stem_heads",
            "stem_head_dim",
            "head_heads",
            "head_head_dim",
        )
        require_dropout(self, "trunk_dropout", "stem_dropout", "head_dropout")
        if self.hidden_dim % self.trunk_heads or self.hidden_dim % 4:
            raise ConfigError(f"policy.hidden_dim {self.hidden_dim} must be divisible by trunk_heads and by 4")
        if not self.stem_mlp_widths or any(not isinstance(w, int) or w < 1 for w in self.stem_mlp_widths):
            raise ConfigError(f"policy.stem_mlp_widths must be positive integers, got {self.stem_mlp_widths!r}")
