"""Inference copies (policy/optimize.py): BatchNorm folding, channels_last and bf16 backbones keep the maths."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
import torch
from conftest import POLICIES
from torch import nn
from torchvision.ops import FrozenBatchNorm2d

from human2locoman.policy.base import Policy
from human2locoman.policy.export import check_export, export_policy, load_exported
from human2locoman.policy.layers import ResNet18Features, resnet18_features
from human2locoman.policy.optimize import Bfloat16Backbone, inference_copy

EMBODIMENT = "locoman_unimanual_right"


def _randomise_norms(module: nn.Module, seed: int = 0) -> None:
    """Give every BatchNorm non-trivial running statistics and affine weights, as a trained one has."""
    generator = torch.Generator().manual_seed(seed)
    for norm in module.modules():
        if isinstance(norm, nn.BatchNorm2d | FrozenBatchNorm2d):
            channels = norm.running_mean.shape[0]
            norm.running_mean.copy_(torch.randn(channels, generator=generator) * 0.5)
            norm.running_var.copy_(torch.rand(channels, generator=generator) + 0.5)
            with torch.no_grad():
                norm.weight.copy_(torch.rand(channels, generator=generator) + 0.5)
                norm.bias.copy_(torch.randn(channels, generator=generator) * 0.2)


def _norms(module: nn.Module) -> int:
    return sum(isinstance(m, nn.BatchNorm2d | FrozenBatchNorm2d) for m in module.modules())


@pytest.mark.parametrize("norm", ["batch", "frozen_batch"])
@torch.no_grad()
def test_folded_backbone_computes_the_same_features(norm: str) -> None:
    torch.manual_seed(0)
    backbone = resnet18_features(norm)  # type: ignore[arg-type]
    _randomise_norms(backbone)
    backbone.eval()
    images = torch.randn(2, 3, 40, 72)
    expected = backbone(images)
    assert _norms(backbone) == 20
    backbone.fold_batchnorm()
    assert _norms(backbone) == 0
    torch.testing.assert_close(backbone(images), expected, rtol=1e-4, atol=1e-4 * float(expected.abs().max()))


def test_folding_needs_eval_mode_and_leaves_group_norm_alone() -> None:
    with pytest.raises(RuntimeError, match="eval mode"):
        resnet18_features("batch").fold_batchnorm()
    backbone = resnet18_features("group").eval()
    before = {k: v.clone() for k, v in backbone.state_dict().items()}
    backbone.fold_batchnorm()
    after = backbone.state_dict()
    assert before.keys() == after.keys() and all(torch.equal(before[k], after[k]) for k in before)


def _eager(policy: Policy, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    with torch.no_grad():
        return policy.eval().predict(EMBODIMENT, batch)


@pytest.mark.parametrize("name", POLICIES)
def test_fp32_inference_copy_matches_eager(name: str, make_policy: Callable, make_batch: Callable) -> None:
    policy = make_policy(name, [EMBODIMENT])
    _randomise_norms(policy)
    batch = make_batch([EMBODIMENT], batch_size=2, seed=1)[EMBODIMENT]
    norms = _norms(policy)
    copy = inference_copy(policy)
    assert _norms(copy) == 0 and not copy.training
    assert _norms(policy) == norms and norms > 0, "the original keeps its BatchNorm layers"
    convs = [m for m in copy.modules() if isinstance(m, nn.Conv2d)]
    assert convs and all(m.weight.is_contiguous(memory_format=torch.channels_last) for m in convs)
    expected = _eager(policy, batch)
    with torch.no_grad():
        got = copy.predict(EMBODIMENT, batch)
    for modality, value in expected.items():
        torch.testing.assert_close(got[modality], value, rtol=1e-4, atol=1e-4)


@pytest.mark.parametrize("name", ["mxt", "hpt"])
def test_bf16_copy_runs_its_backbones_in_bf16_and_stays_close(
    name: str, make_policy: Callable, make_batch: Callable
) -> None:
    policy = make_policy(name, [EMBODIMENT])
    _randomise_norms(policy)
    batch = make_batch([EMBODIMENT], batch_size=2, seed=2)[EMBODIMENT]
    copy = inference_copy(policy, bf16=True)
    backbones = [m for m in copy.modules() if isinstance(m, Bfloat16Backbone)]
    assert backbones and all(isinstance(b.backbone, ResNet18Features) for b in backbones)
    assert all(p.dtype == torch.bfloat16 for b in backbones for p in b.parameters())
    assert all(p.dtype == torch.float32 for p in copy.trunk.parameters())
    expected = _eager(policy, batch)
    with torch.no_grad():
        got = copy.predict(EMBODIMENT, batch)
    for modality, value in expected.items():
        assert got[modality].dtype == torch.float32
        error = float((got[modality] - value).abs().max())
        assert 0.0 < error < 0.05 * float(value.abs().max()) + 0.05, f"{modality}: bf16 off by {error}"


def test_export_of_the_inference_copy_matches_eager(
    tmp_path: Path, make_policy: Callable, make_batch: Callable
) -> None:
    policy = make_policy("mxt", [EMBODIMENT])
    _randomise_norms(policy)
    copy = inference_copy(policy)
    traced_on = make_batch([EMBODIMENT], seed=3)[EMBODIMENT]
    module, _ = load_exported(export_policy(copy, EMBODIMENT, traced_on, tmp_path / "graph.pt2"))
    other = make_batch([EMBODIMENT], seed=4)[EMBODIMENT]
    assert check_export(module, policy, EMBODIMENT, other, atol=1e-4) <= 1e-4
