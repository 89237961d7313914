"""The Policy interface, its config base class and the masked action loss (paper eq. 4-5).

A batch is ``{embodiment_name: {key: (B, ...)}}`` in the dataset's sample format (docs/architecture.md):
``obs.<view>`` (B, 3, H, W), ``obs.<proprio>`` (B, D), ``action.<m>`` (B, h, D), ``is_pad`` (B, h),
``mask.obs.<m>`` / ``mask.action.<m>`` (B, D) bool. Dims are the learning representation's.
"""

from __future__ import annotations

import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor, nn

from human2locoman.config import check, check_int, to_dict
from human2locoman.data.representation import encode_mask, learning_dim
from human2locoman.embodiments import Embodiment, Modalities
from human2locoman.errors import ConfigError
from human2locoman.policy.layers import BackboneName, BackboneNorm, ImageFeatures

PARAMETER_GROUPS = ("trunk", "tokenizers", "detokenizers")
LossKind = Literal["l1", "smooth_l1"]


@dataclass
class PolicyConfig:
    """Options every policy has: the action loss and the image encoder.

    ``backbone``: ``resnet18`` (the paper's) or ``conv``, the CPU scale's small CNN (``layers.ConvFeatures``,
    one 3x3 convolution per entry of ``conv_widths``, output stride 8).
    """

    loss: LossKind = "l1"
    smooth_l1_beta: float = 0.05
    backbone: BackboneName = "resnet18"
    conv_widths: tuple[int, ...] = (32, 32, 64, 64)
    backbone_norm: BackboneNorm = "batch"
    pretrained_backbone: str | None = None
    channels_last: bool = False

    def __post_init__(self) -> None:
        if self.loss not in ("l1", "smooth_l1"):
            raise ConfigError(f"policy.loss must be 'l1' or 'smooth_l1', got {self.loss!r}")
        check(self.smooth_l1_beta > 0, "policy.smooth_l1_beta must be > 0")
        if self.backbone not in ("resnet18", "conv"):
            raise ConfigError(f"policy.backbone must be 'resnet18' or 'conv', got {self.backbone!r}")
        widths = self.conv_widths
        check(
            isinstance(widths, tuple) and len(widths) >= 3 and all(isinstance(w, int) and w >= 1 for w in widths),
            f"policy.conv_widths must be at least 3 positive integers, got {widths!r}",
        )
        if self.pretrained_backbone is not None and self.backbone != "resnet18":
            raise ConfigError("policy.pretrained_backbone is a ResNet-18 state dict: it needs backbone 'resnet18'")
        if self.backbone_norm not in ("group", "batch", "frozen_batch"):
            raise ConfigError(f"policy.backbone_norm must be group, batch or frozen_batch, got {self.backbone_norm!r}")
        if self.pretrained_backbone is not None and self.backbone_norm == "group":
            raise ConfigError("policy.pretrained_backbone needs backbone_norm 'batch' or 'frozen_batch' (torchvision)")

    def image_features(self, dim: int) -> ImageFeatures:
        """This config's image encoder with a projection to width ``dim``: ``(B, 3, H, W)`` -> ``(B, N, dim)``."""
        return ImageFeatures(
            dim, self.backbone_norm, self.pretrained_backbone, self.channels_last, self.backbone, self.conv_widths
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready values (tuples as lists)."""
        return to_dict(self)


def require_positive(config: object, *names: str) -> None:
    """ConfigError unless each named integer field is >= 1."""
    for name in names:
        check_int(f"policy.{name}", getattr(config, name))


def require_dropout(config: object, *names: str) -> None:
    """ConfigError unless each named field is a probability in [0, 1)."""
    for name in names:
        value = getattr(config, name)
        check(isinstance(value, int | float) and 0.0 <= value < 1.0, f"policy.{name} must be in [0, 1), got {value!r}")


def masked_action_loss(
    prediction: Tensor, target: Tensor, dim_mask: Tensor, is_pad: Tensor, kind: LossKind = "l1", beta: float = 0.05
) -> Tensor:
    """Eq. 5: per sample, the mean error over used dims and valid steps; then the mean over the batch.

    ``prediction``, ``target`` (B, h, D); ``dim_mask`` (B, D) bool (True = used); ``is_pad`` (B, h) bool.
    Each sample weighs the same whatever its padding, so the batch mean splits exactly across DDP ranks
    of equal batch size.
    """
    if kind == "l1":
        error = (prediction - target).abs()
    else:
        error = F.smooth_l1_loss(prediction, target, reduction="none", beta=beta)
    weight = (~is_pad).unsqueeze(-1).to(error.dtype) * dim_mask.unsqueeze(-2).to(error.dtype)
    per_sample = (error * weight).sum(dim=(1, 2)) / weight.sum(dim=(1, 2)).clamp(min=1.0)
    return per_sample.mean()


class Policy(nn.Module):
    """Base class: per-embodiment tokenizers, a shared trunk, per-embodiment detokenizers.

    Subclasses set ``config_class``, build ``self.trunk``, ``self.tokenizers`` and ``self.detokenizers``
    (all trainable parameters live under these three names; frozen feature extractors may live
    elsewhere with ``requires_grad=False``) and implement :meth:`compute`.
    """

    config_class: ClassVar[type[PolicyConfig]] = PolicyConfig
    trunk: nn.Module
    tokenizers: nn.ModuleDict
    detokenizers: nn.ModuleDict

    def __init__(
        self,
        config: PolicyConfig,
        *,
        embodiments: Sequence[Embodiment],
        image_sizes: Mapping[str, tuple[int, int]],
        chunk_size: int,
    ) -> None:
        super().__init__()
        if not embodiments:
            raise ConfigError("policy: at least one embodiment is needed")
        names = [e.name for e in embodiments]
        if len(set(names)) != len(names):
            raise ConfigError(f"policy: embodiments listed twice in {names}")
        if any(e.modalities != embodiments[0].modalities for e in embodiments):
            raise ConfigError("policy: all embodiments must share one modality layout")
        if not isinstance(chunk_size, int) or chunk_size < 1:
            raise ConfigError(f"policy: chunk_size must be a positive integer, got {chunk_size!r}")
        for e in embodiments:
            for view in e.images:
                size = image_sizes.get(view)
                if size is None or len(size) != 2 or min(size) < 1:
                    raise ConfigError(f"policy: image_sizes['{view}'] must be (height, width), got {size!r}")
        self.config = config
        self.embodiments = {e.name: e for e in embodiments}
        self.embodiment_names = names
        self.image_sizes = {view: (int(s[0]), int(s[1])) for view, s in image_sizes.items()}
        self.chunk_size = chunk_size
        for e in embodiments:
            for layout in self.modalities.proprio:
                mask = encode_mask(layout, e.proprio_masks[layout.name])
                self.register_buffer(_mask_buffer(e.name, layout.name), torch.from_numpy(mask), persistent=False)

    @property
    def modalities(self) -> Modalities:
        return next(iter(self.embodiments.values())).modalities

    def learning_dims(self, kind: Literal["proprio", "actions"]) -> dict[str, int]:
        """Width of each proprio or action modality in the learning representation."""
        return {layout.name: learning_dim(layout) for layout in getattr(self.modalities, kind)}

    def used_actions(self, embodiment: str) -> list[str]:
        """The action modalities the embodiment acts on (the others get no detokenizer and no loss)."""
        e = self.embodiments[embodiment]
        return [layout.name for layout in self.modalities.actions if e.action_used(layout.name)]

    def action_mask(self, embodiment: str, modality: str) -> np.ndarray:
        """Learning-representation action mask ``(D,)`` bool of the registry."""
        e = self.embodiments[embodiment]
        return encode_mask(self.modalities.action_layout(modality), e.action_masks[modality])

    def proprio(self, embodiment: str, obs: Mapping[str, Tensor], modality: str) -> Tensor:
        """``obs.<modality>`` ``(B, D)`` times the embodiment's static mask (unused dims are exactly 0)."""
        x = obs[f"obs.{modality}"]
        return x * getattr(self, _mask_buffer(embodiment, modality)).to(x.dtype)

    def proprio_vector(self, embodiment: str, obs: Mapping[str, Tensor]) -> Tensor:
        """All proprio modalities, masked and concatenated: ``(B, sum D)``."""
        return torch.cat([self.proprio(embodiment, obs, layout.name) for layout in self.modalities.proprio], dim=-1)

    def split_actions(self, embodiment: str, actions: Tensor) -> dict[str, Tensor]:
        """``(B, h, sum D)`` over all action modalities -> ``{modality: (B, h, D)}`` for the used ones."""
        dims = self.learning_dims("actions")
        parts = dict(zip(dims, actions.split(list(dims.values()), dim=-1), strict=True))
        return {name: parts[name] for name in self.used_actions(embodiment)}

    def tokenizers_of(self, embodiment: str) -> nn.ModuleDict:
        return typing.cast(nn.ModuleDict, self.tokenizers[embodiment])

    def detokenizers_of(self, embodiment: str) -> nn.ModuleDict:
        return typing.cast(nn.ModuleDict, self.detokenizers[embodiment])

    def check_embodiment(self, embodiment: str) -> None:
        if embodiment not in self.embodiments:
            raise ConfigError(f"policy has no embodiment '{embodiment}' (it has: {', '.join(self.embodiment_names)})")

    def compute(self, embodiment: str, obs: Mapping[str, Tensor]) -> tuple[dict[str, Tensor], dict[str, Tensor]]:
        """Predictions ``{modality: (B, h, D)}`` for the used action modalities, and auxiliary losses."""
        raise NotImplementedError

    def predict(self, embodiment: str, obs: Mapping[str, Tensor]) -> dict[str, Tensor]:
        """``{modality: (B, h, D)}`` normalised learning representation; ``obs`` in the sample format."""
        self.check_embodiment(embodiment)
        return self.compute(embodiment, obs)[0]

    def forward(self, batch: Mapping[str, Mapping[str, Tensor]]) -> tuple[Tensor, dict[str, float]]:
        """Loss summed over the batch's embodiments and action modalities; info ``loss/<emb>/<modality>``."""
        terms: dict[str, Tensor] = {}
        for embodiment, sample in batch.items():
            self.check_embodiment(embodiment)
            predictions, auxiliary = self.compute(embodiment, sample)
            for modality, prediction in predictions.items():
                target = sample[f"action.{modality}"]
                mask = sample.get(f"mask.action.{modality}")
                if mask is None:
                    mask = torch.from_numpy(self.action_mask(embodiment, modality)).to(target.device)
                    mask = mask.expand(target.shape[0], -1)
                terms[f"loss/{embodiment}/{modality}"] = masked_action_loss(
                    prediction.float(),
                    target,
                    mask,
                    sample["is_pad"],
                    self.config.loss,
                    self.config.smooth_l1_beta,
                )
            terms.update({f"loss/{embodiment}/{name}": value for name, value in auxiliary.items()})
        if not terms:
            raise ConfigError("policy.forward: the batch holds no embodiment")
        loss = torch.stack(list(terms.values())).sum()
        values = torch.stack([loss.detach(), *(t.detach() for t in terms.values())]).tolist()
        info = dict(zip(["loss", *terms], values, strict=True))
        return loss, info

    def parameter_groups(self) -> dict[str, list[nn.Parameter]]:
        """Trainable parameters by group: ``trunk``, ``tokenizers``, ``detokenizers``."""
        groups: dict[str, list[nn.Parameter]] = {name: [] for name in PARAMETER_GROUPS}
        for name, parameter in self.named_parameters():
            if parameter.requires_grad:
                groups[name.split(".", 1)[0]].append(parameter)
        return groups

    def trunk_state_dict(self) -> dict[str, Tensor]:
        """The shared trunk's weights (keys without the ``trunk.`` prefix), for finetuning transfer."""
        return self.trunk.state_dict()

    def parameter_counts(self) -> dict[str, int]:
        """Number of parameters per top-level part (trainable and frozen)."""
        counts: dict[str, int] = {}
        for name, parameter in self.named_parameters():
            part = name.split(".", 1)[0]
            counts[part] = counts.get(part, 0) + parameter.numel()
        return counts


def _mask_buffer(embodiment: str, modality: str) -> str:
    return f"proprio_mask__{embodiment}__{modality}"
