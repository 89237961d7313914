"""MXT's trunk: dummy tokens are masked, whole unused modalities are masked, the last decoder layer counts."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import torch
from conftest import random_sample_batch

from human2locoman.embodiments import load_embodiments
from human2locoman.policy.mxt.model import MXTPolicy

NO_GRIPPER_YAML = """
embodiments:
  locoman_no_gripper_state:
    body: locoman
    mode: unimanual-right
    images: [main, wrist]
    proprio: {body: [body], eef: [right, left], eef_to_body: [right, left]}
    actions: {body: [body.rpy], eef: [right], gripper: [right]}
"""


@torch.no_grad()
def test_dummy_image_tokens_change_no_output(make_policy: Callable, make_batch: Callable) -> None:
    policy = make_policy("mxt", ["human_bimanual", "locoman_unimanual_right"]).eval()
    assert isinstance(policy, MXTPolicy)
    obs = make_batch(["human_bimanual"], batch_size=2)["human_bimanual"]
    tokens, mask = policy.tokenize("human_bimanual", obs)
    assert mask.dtype == torch.bool and mask.shape == tokens.shape[:2]
    wrist = policy.config.image_tokens["wrist"]
    main = policy.config.image_tokens["main"]
    assert mask[:, main : main + wrist].all() and mask.sum() == 2 * wrist
    reference = policy.decode("human_bimanual", tokens, mask)
    wild = torch.where(mask.unsqueeze(-1), torch.randn_like(tokens) * 1e4, tokens)
    for modality, value in policy.decode("human_bimanual", wild, mask).items():
        torch.testing.assert_close(value, reference[modality], atol=1e-6, rtol=1e-6)
    unmasked = policy.decode("human_bimanual", wild, torch.zeros_like(mask))
    assert not torch.allclose(unmasked["eef"], reference["eef"], atol=1e-3)


@torch.no_grad()
def test_a_whole_unused_proprio_modality_is_masked(tmp_path: Path, make_policy: Callable) -> None:
    path = tmp_path / "extra.yaml"
    path.write_text(NO_GRIPPER_YAML)
    embodiment = load_embodiments(path)["locoman_no_gripper_state"]
    policy = make_policy("mxt", [embodiment]).eval()
    assert "gripper" not in policy.tokenizers["locoman_no_gripper_state"]

    obs = random_sample_batch(embodiment, 2, torch.Generator().manual_seed(1))
    _, mask = policy.tokenize(embodiment.name, obs)
    assert mask[0, -policy.config.proprio_tokens["gripper"] :].all()
    reference = policy.predict(embodiment.name, obs)
    obs["obs.gripper"] = torch.randn(2, 2) * 1e4
    for modality, value in policy.predict(embodiment.name, obs).items():
        torch.testing.assert_close(value, reference[modality], atol=1e-6, rtol=1e-6)


@torch.no_grad()
def test_every_trunk_layer_runs_and_the_last_decoder_layer_is_used(make_policy: Callable, make_batch: Callable) -> None:
    policy = make_policy("mxt", ["locoman_unimanual_right"]).eval()
    obs = make_batch(["locoman_unimanual_right"])["locoman_unimanual_right"]
    calls: list[str] = []
    layers = [*policy.trunk.encoder.layers, *policy.trunk.decoder.layers]
    assert len(policy.trunk.decoder.layers) == 2
    handles = [layer.register_forward_hook(lambda *_, i=i: calls.append(i)) for i, layer in enumerate(layers)]
    reference = policy.predict("locoman_unimanual_right", obs)
    for handle in handles:
        handle.remove()
    assert calls == list(range(len(layers)))
    last = policy.trunk.decoder.layers[-1]
    last.linear2.weight.add_(torch.randn_like(last.linear2.weight))
    changed = policy.predict("locoman_unimanual_right", obs)
    assert not torch.allclose(changed["eef"], reference["eef"], atol=1e-4)
