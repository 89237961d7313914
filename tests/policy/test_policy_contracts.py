"""Contracts every policy keeps: output shapes for each embodiment of Table I, parameter names,
batch independence, masked inputs that change nothing."""

from __future__ import annotations

import re

import pytest
import torch
from conftest import CHUNK, IMAGE_SIZES, POLICIES, random_sample_batch, tiny_config

from human2locoman.data.representation import learning_dim
from human2locoman.embodiments import default_registry
from human2locoman.policy.base import Policy
from human2locoman.policy.registry import build_policy

EMBODIMENTS = default_registry().names()


@pytest.fixture(scope="module", params=POLICIES)
def policy(request: pytest.FixtureRequest) -> Policy:
    """A tiny policy of each kind over all six embodiments, in eval mode."""
    torch.manual_seed(0)
    registry = default_registry()
    built = build_policy(
        request.param,
        tiny_config(request.param),
        embodiments=[registry[n] for n in EMBODIMENTS],
        image_sizes=IMAGE_SIZES,
        chunk_size=CHUNK,
    )
    return built.eval()


def _batch(name: str, size: int, seed: int = 0) -> dict[str, torch.Tensor]:
    return random_sample_batch(default_registry()[name], size, torch.Generator().manual_seed(seed))


@torch.no_grad()
def test_output_shapes_for_every_embodiment(policy: Policy) -> None:
    registry = default_registry()
    for name in EMBODIMENTS:
        embodiment = registry[name]
        out = policy.predict(name, _batch(name, 3))
        expected = {m.name for m in embodiment.modalities.actions if embodiment.action_used(m.name)}
        assert set(out) == expected, name
        for modality, value in out.items():
            dim = learning_dim(embodiment.modalities.action_layout(modality))
            assert value.shape == (3, CHUNK, dim), (name, modality)
            assert torch.isfinite(value).all()
    assert "body" not in policy.predict("locoman_bimanual", _batch("locoman_bimanual", 1))


def test_parameter_names_follow_the_groups(policy: Policy) -> None:
    pattern = re.compile(rf"^(trunk\.|(tokenizers|detokenizers)\.({'|'.join(EMBODIMENTS)})\.[a-z_]+\.)")
    trainable = [n for n, p in policy.named_parameters() if p.requires_grad]
    assert trainable
    assert [n for n in trainable if not pattern.match(n)] == []
    groups = policy.parameter_groups()
    assert sum(len(v) for v in groups.values()) == len(trainable)
    assert all(groups[g] for g in ("trunk", "tokenizers", "detokenizers"))
    assert set(policy.trunk_state_dict()) == {
        k.removeprefix("trunk.") for k in policy.state_dict() if k.startswith("trunk.")
    }


@torch.no_grad()
def test_a_sample_does_not_depend_on_its_batch(policy: Policy) -> None:
    for name in ("human_bimanual", "locoman_unimanual_left"):
        batch = _batch(name, 3)
        together = policy.predict(name, batch)
        for i in range(3):
            alone = policy.predict(name, {k: v[i : i + 1] for k, v in batch.items()})
            for modality, value in alone.items():
                torch.testing.assert_close(value[0], together[modality][i], atol=1e-5, rtol=1e-5)


@torch.no_grad()
def test_unused_proprio_dims_change_nothing(policy: Policy) -> None:
    name = "human_unimanual_right"
    batch = _batch(name, 2)
    reference = policy.predict(name, batch)
    noisy = dict(batch)
    for modality in ("eef", "eef_to_body", "gripper"):
        unused = ~batch[f"mask.obs.{modality}"]
        assert unused.any()
        noisy[f"obs.{modality}"] = torch.where(
            unused, torch.randn_like(batch[f"obs.{modality}"]) * 1e3, batch[f"obs.{modality}"]
        )
    changed = policy.predict(name, noisy)
    for modality, value in reference.items():
        torch.testing.assert_close(changed[modality], value, atol=1e-6, rtol=1e-6)
    noisy["obs.body"] = batch["obs.body"] + 1.0
    assert not torch.allclose(policy.predict(name, noisy)["eef"], reference["eef"], atol=1e-4)
