"""MXT hyperparameters: the paper's appendix tables (trunk, tokenizers, detokenizers)."""

from __future__ import annotations

from dataclasses import dataclass, field

from human2locoman.errors import ConfigError
from human2locoman.policy.base import PolicyConfig, require_dropout, require_positive


def _image_tokens() -> dict[str, int]:
    return {"main": 16, "wrist": 8}


def _proprio_tokens() -> dict[str, int]:
    return {"body": 4, "eef": 4, "eef_to_body": 4, "gripper": 4}


@dataclass
class MXTConfig(PolicyConfig):
    """MXT: per-modality tokenizers -> encoder-decoder trunk -> per-action-modality detokenizers.

    Token counts are per image view / proprio modality; every view and modality of the embodiment
    registry needs one. ``proprio_feature_tokens`` is the number of feature tokens the proprio MLP
    emits for the tokenizer's cross-attention (see ``layers.ProprioFeatures``).
    """

    hidden_dim: int = 128
    trunk_encoder_layers: int = 4
    trunk_decoder_layers: int = 4
    trunk_feedforward_dim: int = 256
    trunk_heads: int = 16
    trunk_dropout: float = 0.1
    tokenizer_heads: int = 4
    tokenizer_head_dim: int = 32
    tokenizer_dropout: float = 0.1
    image_tokens: dict[str, int] = field(default_factory=_image_tokens)
    proprio_tokens: dict[str, int] = field(default_factory=_proprio_tokens)
    proprio_mlp_widths: tuple[int, ...] = (128, 128)
    proprio_feature_tokens: int = 4
    detokenizer_tokens: int = 6
    detokenizer_heads: int = 4
    detokenizer_head_dim: int = 16
    detokenizer_dropout: float = 0.1

    def __post_init__(self) -> None:
        super().__post_init__()
        require_positive(
            self,
            "hidden_dim",
            "trunk_encoder_layers",
            "trunk_decoder_layers",
            "trunk_feedforward_dim",
            "trunk_heads",
            "tokenizer_heads",
            "tokenizer_head_dim",
            "proprio_feature_tokens",
            "detokenizer_tokens",
            "detokenizer_heads",
            "detokenizer_head_dim",
        )
        require_dropout(self, "trunk_dropout", "tokenizer_dropout", "detokenizer_dropout")
        if self.hidden_dim % self.trunk_heads:
            raise ConfigError(
                f"policy.hidden_dim {self.hidden_dim} must be divisible by trunk_heads {self.trunk_heads}"
            )
        if self.hidden_dim % 4:
            raise ConfigError(f"policy.hidden_dim must be divisible by 4 (2D position code), got {self.hidden_dim}")
        if not self.proprio_mlp_widths or any(not isinstance(w, int) or w < 1 for w in self.proprio_mlp_widths):
            raise ConfigError(f"policy.proprio_mlp_widths must be positive integers, got {self.proprio_mlp_widths!r}")
        for name in ("image_tokens", "proprio_tokens"):
            counts = getattr(self, name)
            if not isinstance(counts, dict) or any(not isinstance(n, int) or n < 1 for n in counts.values()):
                raise ConfigError(f"policy.{name} must map each modality to a positive token count, got {counts!r}")

    def tokens_of(self, kind: str, modality: str) -> int:
        """Query tokens of an image view (``kind="image"``) or proprio modality (``kind="proprio"``)."""
        counts = self.image_tokens if kind == "image" else self.proprio_tokens
        if modality not in counts:
            raise ConfigError(f"policy.{kind}_tokens has no entry for '{modality}' (has: {sorted(counts)})")
        return counts[modality]
