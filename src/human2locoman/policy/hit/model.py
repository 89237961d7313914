"""HIT in this framework: a decoder-only Transformer over one sequence

    [proprio token | image feature tokens (N) | h action queries | N future-feature queries]

(N: every feature-map position of every view, or ``token_grid`` pooled positions per view.)

Per embodiment: the image encoder (ResNet-18, finetuned, shared by its views, 1x1 projection, 2D sine
position and view embedding) and the proprio projection (tokenizers), an action head and a feature
head (detokenizers); shared: the self-attention stack and the queries (trunk).

Auxiliary loss (HIT's): the feature queries predict the image feature tokens at the chunk's end, L2,
weighted by ``feature_loss_weight``. The target is the encoder's (detached) tokens of the batch's
``future.<view>`` images (B, 3, H, W), which the data pipeline adds with ``data.future_images`` (on in
every HIT preset); without them the current frame's tokens are the target (then the loss only keeps
visual content in the stack).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from human2locoman.embodiments import Embodiment
from human2locoman.policy.base import Policy
from human2locoman.policy.hit.config import HITConfig
from human2locoman.policy.layers import sine_position_2d, transformer_encoder


class ImageEncoder(nn.Module):
    """Views -> feature tokens and their position codes: ``[(B, 3, H, W)]`` -> 2 x ``(B, N, C)``."""

    def __init__(self, num_views: int, config: HITConfig) -> None:
        super().__init__()
        self.features = config.image_features(config.hidden_dim)
        self.token_grid = config.token_grid
        self.view_embedding = nn.Parameter(torch.zeros(num_views, config.hidden_dim))

    def forward(self, images: Sequence[Tensor]) -> tuple[Tensor, Tensor]:
        """Projected features without position codes ``(B, N, C)`` and each token's position ``(N, C)``."""
        contents, positions = [], []
        for i, x in enumerate(images):
            projected = self.features.project(self.features.feature_map(x))
            if self.token_grid is not None:
                projected = F.adaptive_avg_pool2d(projected, self.token_grid)
            _, dim, height, width = projected.shape
            contents.append(projected.flatten(2).mT)
            code = sine_position_2d(height, width, dim, x.device).to(projected.dtype)
            positions.append(code + self.view_embedding[i])
        return torch.cat(contents, dim=1), torch.cat(positions, dim=0)


class DecoderOnlyTrunk(nn.Module):
    """The shared stack and queries.

    ``(B, 1, C)`` proprio, ``(B, N, C)`` image tokens, ``(N, C)`` positions -> ``(B, h, C)`` action and
    ``(B, N, C)`` future-feature outputs.
    """

    def __init__(self, chunk_size: int, config: HITConfig) -> None:
        super().__init__()
        dim = config.hidden_dim
        self.proprio_position = nn.Parameter(torch.randn(1, dim) * 0.02)
        self.action_queries = nn.Parameter(torch.randn(chunk_size, dim) * 0.02)
        self.future_embedding = nn.Parameter(torch.randn(1, dim) * 0.02)
        self.blocks = transformer_encoder(
            dim, config.heads, config.feedforward_dim, config.encoder_layers + config.decoder_layers, config.dropout
        )

    def forward(self, proprio: Tensor, image_tokens: Tensor, image_positions: Tensor) -> tuple[Tensor, Tensor]:
        batch, n_image = proprio.shape[0], image_tokens.shape[1]
        sequence = torch.cat(
            [
                proprio + self.proprio_position,
                image_tokens + image_positions,
                self.action_queries.expand(batch, -1, -1),
                (image_positions + self.future_embedding).expand(batch, -1, -1),
            ],
            dim=1,
        )
        out = self.blocks(sequence)
        n_actions = self.action_queries.shape[0]
        return out[:, 1 + n_image : 1 + n_image + n_actions], out[:, 1 + n_image + n_actions :]


class HITPolicy(Policy):
    config_class = HITConfig
    config: HITConfig

    def __init__(
        self,
        config: HITConfig,
        *,
        embodiments: Sequence[Embodiment],
        image_sizes: Mapping[str, tuple[int, int]],
        chunk_size: int,
    ) -> None:
        super().__init__(config, embodiments=embodiments, image_sizes=image_sizes, chunk_size=chunk_size)
        dim = config.hidden_dim
        proprio_dim = sum(self.learning_dims("proprio").values())
        action_dim = sum(self.learning_dims("actions").values())
        self.tokenizers = nn.ModuleDict(
            {
                e.name: nn.ModuleDict(
                    {"image": ImageEncoder(len(e.images), config), "proprio": nn.Linear(proprio_dim, dim)}
                )
                for e in embodiments
            }
        )
        self.trunk = DecoderOnlyTrunk(chunk_size, config)
        self.detokenizers = nn.ModuleDict(
            {
                e.name: nn.ModuleDict({"action": nn.Linear(dim, action_dim), "image_features": nn.Linear(dim, dim)})
                for e in embodiments
            }
        )

    def compute(self, embodiment: str, obs: Mapping[str, Tensor]) -> tuple[dict[str, Tensor], dict[str, Tensor]]:
        tokenizers, heads = self.tokenizers_of(embodiment), self.detokenizers_of(embodiment)
        views = self.embodiments[embodiment].images
        images = [obs[f"obs.{view}"] for view in views]
        content, positions = tokenizers["image"](images)
        proprio = tokenizers["proprio"](self.proprio_vector(embodiment, obs)).unsqueeze(1)
        action_out, feature_out = self.trunk(proprio.to(content.dtype), content, positions)
        predictions = self.split_actions(embodiment, heads["action"](action_out))
        if all(f"future.{view}" in obs for view in views):
            with torch.no_grad():
                target = tokenizers["image"]([obs[f"future.{view}"] for view in views])[0]
        else:
            target = content.detach()
        feature_loss = F.mse_loss(heads["image_features"](feature_out).float(), target.float())
        return predictions, {"image_features": self.config.feature_loss_weight * feature_loss}
