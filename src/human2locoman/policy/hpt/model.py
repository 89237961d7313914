"""HPT in this framework: a frozen ResNet-18 feature extractor shared by all embodiments; per-embodiment
stems (image: MLP per feature-map cell, then 16 tokens by cross-attention over all views; state: MLP,
then 16 tokens); a 16-block self-attention trunk; per-embodiment one action head for all action dims.

Frozen features can be computed once (:meth:`HPTPolicy.image_features`) and passed in the batch as
``features.<view>`` ``(B, 512, h, w)``, which then replaces ``obs.<view>``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import torch
from torch import Tensor, nn

from human2locoman.embodiments import Embodiment
from human2locoman.policy.base import Policy
from human2locoman.policy.hpt.config import HPTConfig
from human2locoman.policy.layers import (
    MLP,
    ChunkHead,
    ProprioTokenizer,
    TokenPool,
    image_backbone,
    sine_position_2d,
    transformer_encoder,
)


class ImageStem(nn.Module):
    """Frozen feature maps of the views -> ``num_tokens`` tokens: ``[(B, channels, h, w)]`` -> ``(B, T, C)``."""

    def __init__(self, num_views: int, channels: int, config: HPTConfig) -> None:
        super().__init__()
        dim = config.hidden_dim
        self.norm = nn.LayerNorm(channels)
        self.mlp = nn.Sequential(MLP(channels, config.stem_mlp_widths), nn.ReLU())
        self.project = nn.Linear(config.stem_mlp_widths[-1], dim)
        self.view_embedding = nn.Parameter(torch.zeros(num_views, dim))
        self.cross_attn = TokenPool(
            config.image_tokens, dim, dim, config.stem_heads, config.stem_head_dim, config.stem_dropout
        )

    def forward(self, feature_maps: Sequence[Tensor]) -> Tensor:
        context = []
        for i, features in enumerate(feature_maps):
            _, _, height, width = features.shape
            cells = self.project(self.mlp(self.norm(features.flatten(2).transpose(1, 2))))
            position = sine_position_2d(height, width, cells.shape[-1], cells.device).to(cells.dtype)
            context.append(cells + position + self.view_embedding[i])
        return self.cross_attn(torch.cat(context, dim=1))


class SelfAttentionTrunk(nn.Module):
    """Learned positions + a pre-norm Transformer stack: ``(B, N, C)`` -> ``(B, N, C)``."""

    def __init__(self, num_tokens: int, config: HPTConfig) -> None:
        super().__init__()
        self.input_position = nn.Parameter(torch.randn(num_tokens, config.hidden_dim) * 0.02)
        self.blocks = transformer_encoder(
            config.hidden_dim,
            config.trunk_heads,
            config.trunk_feedforward_dim,
            config.trunk_blocks,
            config.trunk_dropout,
        )

    def forward(self, tokens: Tensor) -> Tensor:
        return self.blocks(tokens + self.input_position)


class HPTPolicy(Policy):
    config_class = HPTConfig
    config: HPTConfig

    def __init__(
        self,
        config: HPTConfig,
        *,
        embodiments: Sequence[Embodiment],
        image_sizes: Mapping[str, tuple[int, int]],
        chunk_size: int,
    ) -> None:
        super().__init__(config, embodiments=embodiments, image_sizes=image_sizes, chunk_size=chunk_size)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(config.frozen_backbone_seed)
            self.encoder, channels = image_backbone(
                config.backbone, config.backbone_norm, config.pretrained_backbone, config.conv_widths
            )
        self.encoder.requires_grad_(False).eval()
        if config.channels_last:
            self.encoder.to(memory_format=torch.channels_last)
        proprio_dim = sum(self.learning_dims("proprio").values())
        self.tokenizers = nn.ModuleDict(
            {
                e.name: nn.ModuleDict(
                    {
                        "image": ImageStem(len(e.images), channels, config),
                        "state": ProprioTokenizer(
                            proprio_dim,
                            config.stem_mlp_widths,
                            config.state_feature_tokens,
                            config.state_tokens,
                            config.hidden_dim,
                            config.stem_heads,
                            config.stem_head_dim,
                            config.stem_dropout,
                        ),
                    }
                )
                for e in embodiments
            }
        )
        self.trunk = SelfAttentionTrunk(config.image_tokens + config.state_tokens, config)
        action_dim = sum(self.learning_dims("actions").values())
        self.detokenizers = nn.ModuleDict(
            {
                e.name: nn.ModuleDict(
                    {
                        "action": ChunkHead(
                            chunk_size,
                            config.hidden_dim,
                            action_dim,
                            config.head_heads,
                            config.head_head_dim,
                            config.head_dropout,
                        )
                    }
                )
                for e in embodiments
            }
        )

    def train(self, mode: bool = True) -> HPTPolicy:
        """The frozen encoder stays in eval mode."""
        super().train(mode)
        self.encoder.eval()
        return self

    @torch.no_grad()
    def image_features(self, images: Tensor) -> Tensor:
        """Frozen ResNet-18 features ``(B, 3, H, W)`` -> ``(B, 512, h, w)`` (cacheable: they never change)."""
        if self.config.channels_last:
            images = images.contiguous(memory_format=torch.channels_last)
        return self.encoder(images)

    def compute(self, embodiment: str, obs: Mapping[str, Tensor]) -> tuple[dict[str, Tensor], dict[str, Tensor]]:
        tokenizers = self.tokenizers_of(embodiment)
        feature_maps = [
            obs[f"features.{view}"] if f"features.{view}" in obs else self.image_features(obs[f"obs.{view}"])
            for view in self.embodiments[embodiment].images
        ]
        image_tokens = tokenizers["image"](feature_maps)
        state_tokens = tokenizers["state"](self.proprio_vector(embodiment, obs))
        tokens = self.trunk(torch.cat([image_tokens, state_tokens.to(image_tokens.dtype)], dim=1))
        return self.split_actions(embodiment, self.detokenizers_of(embodiment)["action"](tokens)), {}
