"""What the baselines add: HPT's frozen, cacheable features; HIT's image-feature loss."""

from __future__ import annotations

from collections.abc import Callable

import pytest
import torch

from human2locoman.policy.hpt.model import HPTPolicy

NAME = "locoman_unimanual_right"


def test_hpt_encoder_is_frozen_seeded_and_cacheable(make_policy: Callable, make_batch: Callable) -> None:
    policy = make_policy("hpt", [NAME]).train()
    assert isinstance(policy, HPTPolicy)
    assert not policy.encoder.training
    assert not any(p.requires_grad for p in policy.encoder.parameters())
    torch.manual_seed(123)
    other = make_policy("hpt", ["human_bimanual"])
    for a, b in zip(policy.encoder.parameters(), other.encoder.parameters(), strict=True):
        torch.testing.assert_close(a, b)
    obs = make_batch([NAME])[NAME]
    policy.eval()
    with torch.no_grad():
        direct = policy.predict(NAME, obs)
        cached = {**obs, **{f"features.{v}": policy.image_features(obs[f"obs.{v}"]) for v in ("main", "wrist")}}
        cached["obs.main"] = torch.full_like(obs["obs.main"], float("nan"))
        from_cache = policy.predict(NAME, cached)
    for modality, value in direct.items():
        torch.testing.assert_close(from_cache[modality], value)


def test_hit_adds_a_weighted_image_feature_loss(make_policy: Callable, make_batch: Callable) -> None:
    batch = make_batch([NAME])
    policy = make_policy("hit", [NAME]).eval()
    unweighted = make_policy("hit", [NAME], feature_loss_weight=0.0).eval()
    with torch.no_grad():
        loss, info = policy(batch)
        _, info_zero = unweighted(batch)
        future = {
            NAME: {**batch[NAME], "future.main": -batch[NAME]["obs.main"], "future.wrist": batch[NAME]["obs.wrist"]}
        }
        _, info_future = policy(future)
    key = f"loss/{NAME}/image_features"
    assert info[key] > 0 and info_zero[key] == 0
    assert info_future[key] != info[key]
    assert info_future[f"loss/{NAME}/eef"] == info[f"loss/{NAME}/eef"]
    assert loss.item() == pytest.approx(sum(v for k, v in info.items() if k != "loss"), rel=1e-6)


def test_hit_feature_target_is_the_future_frames_features(make_policy: Callable, make_batch: Callable) -> None:
    batch = make_batch([NAME])[NAME]
    policy = make_policy("hit", [NAME]).eval()
    shifted = {f"future.{v}": batch[f"obs.{v}"].roll(1, dims=-1) for v in ("main", "wrist")}
    with torch.no_grad():
        _, auxiliary = policy.compute(NAME, batch)
        _, same_frame = policy.compute(NAME, {**batch, **{f"future.{v}": batch[f"obs.{v}"] for v in ("main", "wrist")}})
        _, future = policy.compute(NAME, {**batch, **shifted})
        content, _ = policy.tokenizers_of(NAME)["image"]([shifted["future.main"], shifted["future.wrist"]])
        _, feature_out = policy.trunk(
            policy.tokenizers_of(NAME)["proprio"](policy.proprio_vector(NAME, batch)).unsqueeze(1),
            *policy.tokenizers_of(NAME)["image"]([batch["obs.main"], batch["obs.wrist"]]),
        )
        prediction = policy.detokenizers_of(NAME)["image_features"](feature_out)
    assert same_frame["image_features"] == auxiliary["image_features"]  # no future frame = the current one
    expected = policy.config.feature_loss_weight * torch.nn.functional.mse_loss(prediction, content)
    torch.testing.assert_close(future["image_features"], expected)
    assert future["image_features"] != auxiliary["image_features"]
