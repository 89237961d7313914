"""The masked action loss (eq. 4-5) and the loss a policy's forward returns."""

from __future__ import annotations

from collections.abc import Callable

import pytest
import torch

from human2locoman.policy.base import masked_action_loss


def _manual_l1(prediction: torch.Tensor, target: torch.Tensor, mask: torch.Tensor, is_pad: torch.Tensor) -> float:
    per_sample = []
    for j in range(prediction.shape[0]):
        steps = [s for s in range(prediction.shape[1]) if not is_pad[j, s]]
        dims = [d for d in range(prediction.shape[2]) if mask[j, d]]
        total = sum(abs(prediction[j, s, d] - target[j, s, d]).item() for s in steps for d in dims)
        per_sample.append(total / (len(steps) * len(dims)))
    return sum(per_sample) / len(per_sample)


def _example() -> tuple[torch.Tensor, ...]:
    g = torch.Generator().manual_seed(0)
    prediction, target = torch.randn(3, 4, 5, generator=g), torch.randn(3, 4, 5, generator=g)
    mask = torch.tensor([[True, True, False, True, False]] * 3)
    is_pad = torch.zeros(3, 4, dtype=torch.bool)
    is_pad[1, 2:] = True
    is_pad[2, 1:] = True
    return prediction, target, mask, is_pad


def test_loss_matches_the_per_sample_definition() -> None:
    prediction, target, mask, is_pad = _example()
    value = masked_action_loss(prediction, target, mask, is_pad).item()
    assert value == pytest.approx(_manual_l1(prediction, target, mask, is_pad), rel=1e-6)


def test_loss_ignores_masked_dims_and_padded_steps() -> None:
    prediction, target, mask, is_pad = _example()
    reference = masked_action_loss(prediction, target, mask, is_pad)
    ignored = target.clone()
    ignored[:, :, ~mask[0]] = 1e6
    ignored[is_pad] = -1e6
    torch.testing.assert_close(masked_action_loss(prediction, ignored, mask, is_pad), reference)
    used = target.clone()
    used[0, 0, 0] += 1.0
    assert masked_action_loss(prediction, used, mask, is_pad) > reference


def test_smooth_l1_is_quadratic_below_beta() -> None:
    prediction = torch.zeros(1, 1, 2)
    target = torch.tensor([[[0.01, 1.0]]])
    mask, is_pad = torch.ones(1, 2, dtype=torch.bool), torch.zeros(1, 1, dtype=torch.bool)
    value = masked_action_loss(prediction, target, mask, is_pad, kind="smooth_l1", beta=0.05)
    expected = (0.5 * 0.01**2 / 0.05 + (1.0 - 0.025)) / 2
    assert value.item() == pytest.approx(expected, rel=1e-5)


def test_forward_sums_the_used_modalities_of_each_embodiment(make_policy: Callable, make_batch: Callable) -> None:
    names = ["human_bimanual", "locoman_bimanual"]
    policy = make_policy("mxt", names).eval()
    batch = make_batch(names)
    with torch.no_grad():
        loss, info = policy(batch)
        without_masks = {n: {k: v for k, v in b.items() if not k.startswith("mask.action")} for n, b in batch.items()}
        loss_registry_masks, _ = policy(without_masks)
    expected_keys = {f"loss/human_bimanual/{m}" for m in ("body", "eef", "gripper")}
    expected_keys |= {"loss/locoman_bimanual/eef", "loss/locoman_bimanual/gripper"}
    assert set(info) == {"loss", *expected_keys}
    assert loss.item() == pytest.approx(sum(info[k] for k in expected_keys), rel=1e-6)
    assert info["loss"] == pytest.approx(loss.item())
    torch.testing.assert_close(loss_registry_masks, loss)
