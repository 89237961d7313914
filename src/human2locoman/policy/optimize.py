"""An inference copy of a policy: the same function, computed faster (used by ``InferencePolicy``).

* every image encoder's eval-mode BatchNorm folded into the convolution before it (``fold_batchnorm``);
* every convolution's weight in channels_last memory format (oneDNN then runs the whole backbone NHWC);
* with ``bf16``, each image encoder (ResNet-18 or small CNN) holds its weights in bfloat16 and runs on a
  bfloat16 copy of its input, returning float32: ResNet-18s are ~3/4 of the cost and gain 2-3x on CPUs with
  AMX/AVX-512 BF16;
  the tokenizers' attention, trunk and heads stay float32 (at batch 1 autocast's per-op casts cost more
  than bf16 saves there). No autocast is needed around the copy.

Without ``bf16`` the copy has the policy's maths up to float rounding (tests/policy check both).
"""

from __future__ import annotations

import copy

import torch
from torch import Tensor, nn

from human2locoman.policy.base import Policy
from human2locoman.policy.layers import ConvFeatures, ResNet18Features


class Bfloat16Backbone(nn.Module):
    """Runs ``backbone`` (weights in bf16) on ``x.bfloat16()``; returns the input's dtype: ``(B, 3, H, W)`` in."""

    def __init__(self, backbone: nn.Module) -> None:
        super().__init__()
        self.backbone = backbone.to(torch.bfloat16)

    def forward(self, x: Tensor) -> Tensor:
        return self.backbone(x.to(torch.bfloat16)).to(x.dtype)


def inference_copy(policy: Policy, device: str | torch.device = "cpu", bf16: bool = False) -> Policy:
    """An eval-mode copy of ``policy`` on ``device``: folded BatchNorm, channels_last (and bf16) backbones."""
    model = copy.deepcopy(policy).to(device).eval()
    for module in model.modules():
        if isinstance(module, ResNet18Features | ConvFeatures):
            module.fold_batchnorm()
        if isinstance(module, nn.Conv2d):
            module.to(memory_format=torch.channels_last)
    if bf16:
        for parent in list(model.modules()):
            for name, child in parent.named_children():
                if isinstance(child, ResNet18Features | ConvFeatures):
                    setattr(parent, name, Bfloat16Backbone(child))
    return model
