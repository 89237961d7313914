"""HIT hyperparameters: the paper's Table HIT."""

from __future__ import annotations

from dataclasses import dataclass

from human2locoman.config import check, check_int
from human2locoman.errors import ConfigError
from human2locoman.policy.base import PolicyConfig, require_dropout, require_positive


@dataclass
class HITConfig(PolicyConfig):
    """HIT: one decoder-only (self-attention) stack over proprio, image features and queries.

    The table's "4 encoder + 4 decoder layers" become ``encoder_layers + decoder_layers`` = 8 blocks of
    one stack: HIT has no separate encoder. ``feedforward_dim`` is not in the paper (512 chosen).
    ``feature_loss_weight`` weighs the L2 loss on predicted image features. ``token_grid`` (rows, columns)
    average-pools each view's feature map to that many tokens (the CPU scale's deviation, as MXT's
    ``image_tokens``); ``None`` keeps one token per feature-map position, as the paper's HIT.
    """

    hidden_dim: int = 128
    encoder_layers: int = 4
    decoder_layers: int = 4
    heads: int = 8
    feedforward_dim: int = 512
    dropout: float = 0.1
    feature_loss_weight: float = 0.001
    token_grid: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        require_positive(self, "hidden_dim", "heads", "feedforward_dim")
        if not isinstance(self.encoder_layers, int) or not isinstance(self.decoder_layers, int):
            raise ConfigError("policy.encoder_layers and decoder_layers must be integers")
        if self.encoder_layers < 0 or self.decoder_layers < 0 or self.encoder_layers + self.decoder_layers < 1:
            raise ConfigError("policy.encoder_layers + decoder_layers must be at least 1 (neither negative)")
        require_dropout(self, "dropout")
        if self.hidden_dim % self.heads or self.hidden_dim % 4:
            raise ConfigError(f"policy.hidden_dim {self.hidden_dim} must be divisible by heads and by 4")
        if self.feature_loss_weight < 0:
            raise ConfigError(f"policy.feature_loss_weight must be >= 0, got {self.feature_loss_weight}")
        grid = self.token_grid
        if grid is not None:
            shape_ok = isinstance(grid, tuple) and len(grid) == 2
            check(shape_ok, f"policy.token_grid must be [rows, columns], got {grid!r}")
            for n in grid:
                check_int("policy.token_grid", n)
