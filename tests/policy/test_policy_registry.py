"""The registry and the typed configs: names, validation, JSON round trip, local pretrained weights."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest
import torch
import torchvision
from conftest import CHUNK, IMAGE_SIZES

from human2locoman.embodiments import default_registry
from human2locoman.errors import ConfigError, DataError
from human2locoman.policy.base import Policy
from human2locoman.policy.mxt.config import MXTConfig
from human2locoman.policy.registry import (
    POLICIES,
    available_policies,
    build_policy,
    make_config,
    register_policy,
)


def test_the_four_policies_are_available() -> None:
    # Other tests may register policies of their own; the built-ins are always there.
    assert {"hit", "hpt", "mxt", "mxt_agg"} <= set(available_policies())
    with pytest.raises(ConfigError, match=r"^unknown policy 'act' \(known: hit, hpt, mxt, mxt_agg"):
        make_config("act")


@pytest.mark.parametrize("name", ["hit", "hpt", "mxt", "mxt_agg"])
def test_config_json_round_trip(name: str) -> None:
    config = make_config(name)
    assert make_config(name, json.loads(json.dumps(config.to_dict()))) == config


@pytest.mark.parametrize(
    ("name", "values", "field"),
    [
        ("mxt", {"hidden_dim": 0}, "hidden_dim"),
        ("mxt", {"trunk_dropout": 1.5}, "trunk_dropout"),
        ("mxt", {"trunk_heads": 5}, "trunk_heads"),
        ("mxt", {"loss": "l2"}, "loss"),
        ("mxt", {"proprio_tokens": {"body": 0}}, "proprio_tokens"),
        ("mxt", {"pretrained_backbone": "r18.pth", "backbone_norm": "group"}, "pretrained_backbone"),
        ("mxt", {"hiden_dim": 64}, "hiden_dim"),
        ("hpt", {"stem_mlp_widths": []}, "stem_mlp_widths"),
        ("hit", {"feature_loss_weight": -1.0}, "feature_loss_weight"),
    ],
)
def test_bad_options_name_the_field(name: str, values: dict, field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        make_config(name, values)


def test_a_view_without_a_token_count_is_a_config_error() -> None:
    embodiment = default_registry()["locoman_unimanual_right"]
    with pytest.raises(ConfigError, match="wrist"):
        build_policy(
            "mxt", {"image_tokens": {"main": 4}}, embodiments=[embodiment], image_sizes=IMAGE_SIZES, chunk_size=CHUNK
        )
    with pytest.raises(ConfigError, match="image_sizes"):
        build_policy("mxt", {}, embodiments=[embodiment], image_sizes={"main": (16, 16)}, chunk_size=CHUNK)


def test_a_new_policy_is_one_registration(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(POLICIES, "entries", dict(POLICIES.entries))

    @register_policy("tiny_mean")
    class TinyMean(Policy):
        config_class = MXTConfig

    assert "tiny_mean" in available_policies()
    assert isinstance(make_config("tiny_mean", {"hidden_dim": 64}), MXTConfig)
    with pytest.raises(ConfigError, match="policy 'tiny_mean' is registered twice"):
        register_policy("tiny_mean")(type("Other", (Policy,), {"config_class": MXTConfig}))


def test_pretrained_backbone_is_loaded_from_a_local_file(tmp_path: Path, make_policy: Callable) -> None:
    reference = torchvision.models.resnet18(weights=None)
    path = tmp_path / "resnet18.pth"
    torch.save(reference.state_dict(), path)
    policy = make_policy("mxt", ["human_bimanual"], pretrained_backbone=str(path), backbone_norm="frozen_batch")
    backbone = policy.tokenizers["human_bimanual"]["main"].features.backbone
    torch.testing.assert_close(backbone[0].weight, reference.conv1.weight)
    torch.testing.assert_close(backbone[1].running_var, reference.bn1.running_var)
    torch.save({"conv1.weight": torch.zeros(1)}, tmp_path / "wrong.pth")
    with pytest.raises(DataError, match=r"wrong\.pth"):
        make_policy("mxt", ["human_bimanual"], pretrained_backbone=str(tmp_path / "wrong.pth"), backbone_norm="batch")
    with pytest.raises(DataError, match=r"missing\.pth"):
        make_policy("mxt", ["human_bimanual"], pretrained_backbone=str(tmp_path / "missing.pth"), backbone_norm="batch")
