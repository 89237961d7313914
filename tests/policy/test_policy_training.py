"""Every policy trains on human and robot batches; a tiny MXT overfits one fixed batch."""

from __future__ import annotations

from collections.abc import Callable

import pytest
import torch
from conftest import POLICIES
from torch import nn


@pytest.mark.parametrize("name", POLICIES)
def test_every_policy_trains_on_human_and_robot_batches(name: str, make_policy: Callable, make_batch: Callable) -> None:
    embodiments = ["human_unimanual_right", "locoman_unimanual_right"]
    policy = make_policy(name, embodiments).train()
    batch = make_batch(embodiments, batch_size=2)
    optimizer = torch.optim.Adam([p for p in policy.parameters() if p.requires_grad], lr=1e-3, foreach=True)
    losses = []
    for _ in range(5):
        loss, info = policy(batch)
        assert torch.isfinite(loss)
        assert {k.split("/")[1] for k in info if k.count("/") == 2} == set(embodiments)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        losses.append(loss.item())
    assert losses[-1] < losses[0]


class FixedFeatures(nn.Module):
    """Stands in for a frozen backbone: returns its feature map for the one fixed batch."""

    def __init__(self, feature_map: torch.Tensor) -> None:
        super().__init__()
        self.register_buffer("feature_map", feature_map)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.feature_map


def test_tiny_mxt_overfits_one_batch(make_policy: Callable, make_batch: Callable) -> None:
    """The image backbone stays fixed (its output is computed once: it dominates the cost); the rest learns."""
    name = "human_unimanual_right"
    policy = make_policy("mxt", [name]).train()
    batch = make_batch([name], batch_size=2)
    features = policy.tokenizers[name]["main"].features
    with torch.no_grad():
        features.backbone = FixedFeatures(features.backbone(batch[name]["obs.main"]))
    optimizer = torch.optim.Adam([p for p in policy.parameters() if p.requires_grad], lr=1e-3, foreach=True)
    first = None
    for _ in range(300):
        loss, _ = policy(batch)
        first = loss.item() if first is None else first
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    assert policy(batch)[0].item() < first / 10
