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
from human2locoman.policy.layers import ChunkHead, EncoderDecoderTrunk, ImageTokenizer, ProprioTokenizer
from human2locoman.policy.mxt_agg.config import MXTAggConfig
from human2locoman.policy.registry import register_policy


@register_policy("mxt_agg")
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
        self.trunk = EncoderDecoderTrunk(
            num_inputs=self.image_tokens + self.proprio_tokens,
            num_outputs=c.detokenizer_tokens * len(self.action_dims),
            dim=c.hidden_dim,
            heads=c.trunk_heads,
            feedforward=c.trunk_feedforward_dim,
            encoder_layers=c.trunk_encoder_layers,
            decoder_layers=c.trunk_decoder_layers,
            dropout=c.trunk_dropout,
        )
        self.detokenizers = nn.ModuleDict({e.name: self._build_detokenizers() for e in embodiments})

    def _build_tokenizers(self, embodiment: Embodiment) -> nn.ModuleDict:
        c = self.config
        image = ImageTokenizer(
            len(embodiment.images),
            self.image_tokens,
            c.hidden_dim,
            c.tokenizer_heads,
            c.tokenizer_head_dim,
            c.tokenizer_dropout,
            c.backbone_norm,
            c.pretrained_backbone,
            c.channels_last,
        )
        proprio = ProprioTokenizer(
            sum(self.learning_dims("proprio").values()),
            c.proprio_mlp_widths,
            c.proprio_feature_tokens,
            self.proprio_tokens,
            c.hidden_dim,
            c.tokenizer_heads,
            c.tokenizer_head_dim,
            c.tokenizer_dropout,
        )
        return nn.ModuleDict({"image": image, "proprio": proprio})

    def _build_detokenizers(self) -> nn.ModuleDict:
        c = self.config
        head = ChunkHead(
            self.chunk_size,
            c.hidden_dim,
            sum(self.action_dims.values()),
            c.detokenizer_heads,
            c.detokenizer_head_dim,
            c.detokenizer_dropout,
        )
        return nn.ModuleDict({"action": head})

    def compute(self, embodiment: str, obs: Mapping[str, Tensor]) -> tuple[dict[str, Tensor], dict[str, Tensor]]:
        tokenizers = self.tokenizers_of(embodiment)
        views = self.embodiments[embodiment].images
        image_tokens = tokenizers["image"]([obs[f"obs.{view}"] for view in views])
        proprio_tokens = tokenizers["proprio"](self.proprio_vector(embodiment, obs))
        tokens = torch.cat([image_tokens, proprio_tokens.to(image_tokens.dtype)], dim=1)
        actions = self.detokenizers_of(embodiment)["action"](self.trunk(tokens))
        return self.split_actions(embodiment, actions), {}
