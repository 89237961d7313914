"""MXT-Agg: MXT with one image tokenizer over all views, one proprio tokenizer over all proprio
modalities (concatenated) and one detokenizer for all action dims, as HPT does; the image encoder
is still finetuned and the trunk is MXT's.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import torch
from torch import Tensor, nn

from human2locoman.embodiments import Embodiment
from human2locoman.policy.base import Policy
from human2locoman.policy.mxt.model import (
    build_detokenizer,
    build_image_tokenizer,
    build_proprio_tokenizer,
    build_trunk,
)
from human2locoman.policy.mxt_agg.config import MXTAggConfig


class MXTAggPolicy(Policy):
    config_class = MXTAggConfig
    config: MXTAggConfig

    def __init__(
        self,
        config: MXTAggConfig,
        *,
        embodiments: Sequence[Embodiment],
        image_sizes: Mapping[str, tuple[int, int]],
        chunk_size: int,
    ) -> None:
        super().__init__(config, embodiments=embodiments, image_sizes=image_sizes, chunk_size=chunk_size)
        c = config
        self.image_tokens = sum(c.tokens_of("image", v.name) for v in self.modalities.images)
        self.proprio_tokens = sum(c.tokens_of("proprio", layout.name) for layout in self.modalities.proprio)
        self.action_dims = self.learning_dims("actions")
        self.tokenizers = nn.ModuleDict({e.name: self._build_tokenizers(e) for e in embodiments})
        self.trunk = build_trunk(
            c, self.image_tokens + self.proprio_tokens, c.detokenizer_tokens * len(self.action_dims)
        )
        self.detokenizers = nn.ModuleDict({e.name: self._build_detokenizers() for e in embodiments})

    def _build_tokenizers(self, embodiment: Embodiment) -> nn.ModuleDict:
        image = build_image_tokenizer(self.config, len(embodiment.images), self.image_tokens)
        proprio = build_proprio_tokenizer(self.config, sum(self.learning_dims("proprio").values()), self.proprio_tokens)
        return nn.ModuleDict({"image": image, "proprio": proprio})

    def _build_detokenizers(self) -> nn.ModuleDict:
        head = build_detokenizer(self.config, self.chunk_size, sum(self.action_dims.values()))
        return nn.ModuleDict({"action": head})

    def compute(self, embodiment: str, obs: Mapping[str, Tensor]) -> tuple[dict[str, Tensor], dict[str, Tensor]]:
        tokenizers = self.tokenizers_of(embodiment)
        views = self.embodiments[embodiment].images
        image_tokens = tokenizers["image"]([obs[f"obs.{view}"] for view in views])
        proprio_tokens = tokenizers["proprio"](self.proprio_vector(embodiment, obs))
        tokens = torch.cat([image_tokens, proprio_tokens.to(image_tokens.dtype)], dim=1)
        actions = self.detokenizers_of(embodiment)["action"](self.trunk(tokens))
        return self.split_actions(embodiment, actions), {}
