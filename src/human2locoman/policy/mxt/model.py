"""MXT (paper Fig. 3): per-embodiment, per-modality tokenizers, a shared encoder-decoder trunk,
per-embodiment, per-action-modality detokenizers.

Trunk input: a fixed sequence of slots, one per image view and proprio modality of the registry
(main 16, wrist 8, body 4, eef 4, eef_to_body 4, gripper 4 tokens by default). A slot the embodiment
lacks (a camera view, or a whole unused proprio modality) holds zero dummy tokens that the trunk masks.
Trunk output: ``detokenizer_tokens`` (6) tokens per action modality; each used modality's detokenizer
turns its 6 tokens into an h-step chunk.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Literal

import torch
from torch import Tensor, nn

from human2locoman.embodiments import Embodiment
from human2locoman.policy.base import Policy
from human2locoman.policy.layers import ChunkHead, EncoderDecoderTrunk, ImageTokenizer, ProprioTokenizer
from human2locoman.policy.mxt.config import MXTConfig

SlotKind = Literal["image", "proprio"]


def build_trunk(c: MXTConfig, num_inputs: int, num_outputs: int) -> EncoderDecoderTrunk:
    """MXT's trunk, ``(B, num_inputs, C)`` -> ``(B, num_outputs, C)``, as ``c`` sizes it (MXT-Agg's too)."""
    return EncoderDecoderTrunk(
        num_inputs=num_inputs,
        num_outputs=num_outputs,
        dim=c.hidden_dim,
        heads=c.trunk_heads,
        feedforward=c.trunk_feedforward_dim,
        encoder_layers=c.trunk_encoder_layers,
        decoder_layers=c.trunk_decoder_layers,
        dropout=c.trunk_dropout,
    )


def build_image_tokenizer(c: MXTConfig, views: int, num_tokens: int) -> ImageTokenizer:
    """``views`` camera views -> ``(B, num_tokens, C)``, with ``c``'s backbone and cross-attention."""
    return ImageTokenizer(
        c.image_features(c.hidden_dim),
        views,
        num_tokens,
        c.hidden_dim,
        c.tokenizer_heads,
        c.tokenizer_head_dim,
        c.tokenizer_dropout,
    )


def build_proprio_tokenizer(c: MXTConfig, in_dim: int, num_tokens: int) -> ProprioTokenizer:
    """A proprio vector ``(B, in_dim)`` -> ``(B, num_tokens, C)``, with ``c``'s MLP and cross-attention."""
    return ProprioTokenizer(
        in_dim,
        c.proprio_mlp_widths,
        c.proprio_feature_tokens,
        num_tokens,
        c.hidden_dim,
        c.tokenizer_heads,
        c.tokenizer_head_dim,
        c.tokenizer_dropout,
    )


def build_detokenizer(c: MXTConfig, chunk_size: int, out_dim: int) -> ChunkHead:
    """Trunk tokens -> an action chunk ``(B, chunk_size, out_dim)``, with ``c``'s detokenizer attention."""
    return ChunkHead(
        chunk_size, c.hidden_dim, out_dim, c.detokenizer_heads, c.detokenizer_head_dim, c.detokenizer_dropout
    )


class MXTPolicy(Policy):
    config_class = MXTConfig
    config: MXTConfig

    def __init__(
        self,
        config: MXTConfig,
        *,
        embodiments: Sequence[Embodiment],
        image_sizes: Mapping[str, tuple[int, int]],
        chunk_size: int,
    ) -> None:
        super().__init__(config, embodiments=embodiments, image_sizes=image_sizes, chunk_size=chunk_size)
        slots: list[tuple[SlotKind, str]] = [("image", v.name) for v in self.modalities.images]
        slots += [("proprio", layout.name) for layout in self.modalities.proprio]
        self.slots = [(kind, name, config.tokens_of(kind, name)) for kind, name in slots]
        self.action_names = [layout.name for layout in self.modalities.actions]
        self.tokenizers = nn.ModuleDict({e.name: self._build_tokenizers(e) for e in embodiments})
        self.trunk = build_trunk(
            config, sum(n for _, _, n in self.slots), config.detokenizer_tokens * len(self.action_names)
        )
        self.detokenizers = nn.ModuleDict({e.name: self._build_detokenizers(e) for e in embodiments})
        for e in embodiments:
            dummy = [not self._slot_present(e, kind, name) for kind, name, n in self.slots for _ in range(n)]
            self.register_buffer(f"trunk_mask__{e.name}", torch.tensor(dummy), persistent=False)

    @staticmethod
    def _slot_present(embodiment: Embodiment, kind: SlotKind, name: str) -> bool:
        return embodiment.has_image(name) if kind == "image" else embodiment.proprio_used(name)

    def _build_tokenizers(self, embodiment: Embodiment) -> nn.ModuleDict:
        proprio_dims = self.learning_dims("proprio")
        modules: dict[str, nn.Module] = {}
        for kind, name, n_tokens in self.slots:
            if not self._slot_present(embodiment, kind, name):
                continue
            if kind == "image":
                modules[name] = build_image_tokenizer(self.config, 1, n_tokens)
            else:
                modules[name] = build_proprio_tokenizer(self.config, proprio_dims[name], n_tokens)
        return nn.ModuleDict(modules)

    def _build_detokenizers(self, embodiment: Embodiment) -> nn.ModuleDict:
        dims = self.learning_dims("actions")
        return nn.ModuleDict(
            {
                name: build_detokenizer(self.config, self.chunk_size, dims[name])
                for name in self.used_actions(embodiment.name)
            }
        )

    def tokenize(self, embodiment: str, obs: Mapping[str, Tensor]) -> tuple[Tensor, Tensor]:
        """Trunk input ``(B, N_in, C)`` and its padding mask ``(B, N_in)`` bool (True = dummy token)."""
        tokenizers = self.tokenizers_of(embodiment)
        reference = obs[f"obs.{self.modalities.proprio[0].name}"]
        batch = reference.shape[0]
        parts = []
        for kind, name, n_tokens in self.slots:
            if name not in tokenizers:
                parts.append(reference.new_zeros(batch, n_tokens, self.config.hidden_dim))
            elif kind == "image":
                parts.append(tokenizers[name]([obs[f"obs.{name}"]]))
            else:
                parts.append(tokenizers[name](self.proprio(embodiment, obs, name)))
        tokens = torch.cat([p.to(parts[0].dtype) for p in parts], dim=1)
        mask: Tensor = getattr(self, f"trunk_mask__{embodiment}")
        return tokens, mask.unsqueeze(0).expand(batch, -1)

    def decode(self, embodiment: str, tokens: Tensor, padding_mask: Tensor) -> dict[str, Tensor]:
        """Trunk + detokenizers: ``(B, N_in, C)`` -> ``{modality: (B, h, D)}`` for the used action modalities."""
        outputs = self.trunk(tokens, padding_mask)
        n = self.config.detokenizer_tokens
        heads = self.detokenizers_of(embodiment)
        return {
            name: heads[name](outputs[:, i * n : (i + 1) * n])
            for i, name in enumerate(self.action_names)
            if name in heads
        }

    def compute(self, embodiment: str, obs: Mapping[str, Tensor]) -> tuple[dict[str, Tensor], dict[str, Tensor]]:
        tokens, padding_mask = self.tokenize(embodiment, obs)
        return self.decode(embodiment, tokens, padding_mask), {}
