"""Regression outputs: each policy's predictions, loss and gradients on a fixed seeded batch, against committed
safetensors (``tests/artifacts/policies/<case>.safetensors``), as LeRobot's backward-compatibility tests.

A refactor that changes a number fails here. The tolerance is float noise only (fp32, one thread; Intel and AMD
CPUs take different vector paths). After a change that is meant to alter the numbers, regenerate on purpose with
``make regression-artifacts`` (``python tests/policy/test_policy_regression.py``) and commit the files.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest
import torch
from conftest import CHUNK, random_sample_batch, tiny_config
from safetensors.torch import load_file, save_file

from human2locoman.embodiments import default_registry
from human2locoman.policy.base import Policy
from human2locoman.policy.registry import build_policy

ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts" / "policies"
CASES: dict[str, tuple[str, dict[str, Any]]] = {
    "mxt": ("mxt", {}),
    "mxt_conv": ("mxt", {"backbone": "conv", "conv_widths": [8, 8, 16], "loss": "smooth_l1"}),
    "mxt_agg": ("mxt_agg", {}),
    "hpt": ("hpt", {}),
    "hit": ("hit", {}),
}
"""Case -> (policy, overrides of its tiny config): every policy with the paper's ResNet-18, MXT also with the
CPU recipe's small CNN and smooth-l1 loss."""
SIZES = {"main": (64, 128), "wrist": (64, 64)}
"""Larger than the other policy tests' images: ResNet-18's last stage then has more than one cell per view."""
TOLERANCE = {"rtol": 1e-5, "atol": 1e-5}
GRADIENT_TOLERANCE = {"rtol": 2e-4, "atol": 1e-5}
"""A gradient norm sums thousands of backward products, whose order the CPU's kernels choose (oneDNN picks its
vector path per CPU): on two AMD EPYC machines HPT's tokenizer gradient norm differed by 2.7e-5 relative. The norms
are the coarse check; the predictions and losses, held at ``TOLERANCE``, are what catch a weight changed by 1e-3
(``test_a_small_change_of_one_weight_fails``; it moves the gradient norms by 1e-5 to 7e-5 only)."""


def build_case(case: str) -> tuple[Policy, dict[str, dict[str, torch.Tensor]]]:
    """The case's tiny policy over all six embodiments and its batch of 2 samples per embodiment, both seeded."""
    name, overrides = CASES[case]
    registry = default_registry()
    embodiments = [registry[n] for n in registry.names()]
    torch.manual_seed(0)
    policy = build_policy(
        name, {**tiny_config(name), **overrides}, embodiments=embodiments, image_sizes=SIZES, chunk_size=CHUNK
    )
    generator = torch.Generator().manual_seed(0)
    return policy, {e.name: random_sample_batch(e, 2, generator, image_sizes=SIZES) for e in embodiments}


def regression_outputs(policy: Policy, batch: dict[str, dict[str, torch.Tensor]]) -> dict[str, torch.Tensor]:
    """``predict/<embodiment>/<modality>`` (eval mode, (2, h, D)); ``grad/<group>``, the L2 norm of each parameter
    group's gradient of the eval-mode loss (in train mode, BatchNorm over two samples amplifies rounding past the
    tolerance); ``forward/<info key>``, the train-mode loss and its terms (scalars)."""
    out: dict[str, torch.Tensor] = {}
    policy.eval()
    with torch.no_grad():
        for embodiment, sample in batch.items():
            for modality, value in policy.predict(embodiment, sample).items():
                out[f"predict/{embodiment}/{modality}"] = value
    policy(batch)[0].backward()
    for group, parameters in policy.parameter_groups().items():
        norms = torch.stack([p.grad.double().norm() for p in parameters if p.grad is not None])
        out[f"grad/{group}"] = norms.norm().float()
    policy.train()
    with torch.no_grad():
        _, info = policy(batch)
    out.update({f"forward/{key}": torch.tensor(value) for key, value in info.items()})
    return {key: value.contiguous() for key, value in out.items()}


def assert_matches(case: str, actual: dict[str, torch.Tensor]) -> None:
    path = ARTIFACTS / f"{case}.safetensors"
    assert path.exists(), f"{path} is missing: make regression-artifacts"
    expected = load_file(path)
    assert sorted(actual) == sorted(expected)
    for key, value in expected.items():
        tolerance = GRADIENT_TOLERANCE if key.startswith("grad/") else TOLERANCE
        torch.testing.assert_close(actual[key], value, **tolerance, msg=lambda m, key=key: f"{case} {key}: {m}")


@pytest.mark.parametrize("case", sorted(CASES))
def test_outputs_match_the_committed_artifacts(case: str) -> None:
    assert_matches(case, regression_outputs(*build_case(case)))


def test_a_small_change_of_one_weight_fails() -> None:
    policy, batch = build_case("mxt_conv")
    with torch.no_grad():
        next(policy.trunk.parameters()).view(-1)[0] += 1e-3
    with pytest.raises(AssertionError, match=r"^mxt_conv (forward|grad|predict)/"):
        assert_matches("mxt_conv", regression_outputs(policy, batch))


def write_artifacts() -> None:
    """Regenerate every case's file (on purpose only: the numbers are the contract)."""
    torch.set_num_threads(1)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    for case in sorted(CASES):
        path = ARTIFACTS / f"{case}.safetensors"
        save_file(regression_outputs(*build_case(case)), str(path))
        sys.stdout.write(f"wrote {path}\n")


if __name__ == "__main__":
    write_artifacts()
