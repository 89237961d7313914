"""Device and precision resolution; a bf16 run trains; channels_last and dropout reach the policy config."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from h2l_train_helpers import make_dataset, tiny_config

from human2locoman.errors import ConfigError
from human2locoman.training import precision
from human2locoman.training.presets import load_preset
from human2locoman.training.trainer import Trainer

CPU = torch.device("cpu")


def test_auto_precision_follows_the_hardware(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(precision, "cpu_has_bf16", lambda: True)
    assert precision.resolve_precision("auto", CPU).autocast_dtype == torch.bfloat16
    monkeypatch.setattr(precision, "cpu_has_bf16", lambda: False)
    assert precision.resolve_precision("auto", CPU).autocast_dtype is None
    assert precision.resolve_precision("bf16", CPU).name == "bf16"  # forced: works, only slower
    assert precision.resolve_precision("fp32", CPU).name == "fp32"
    with pytest.raises(ConfigError, match="precision"):
        precision.resolve_precision("fp16", CPU)


def test_device_choice(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert precision.resolve_device("auto") == CPU
    assert precision.resolve_device("cpu") == CPU
    with pytest.raises(ConfigError, match="cuda"):
        precision.resolve_device("cuda")


def test_autocast_context_computes_in_bf16() -> None:
    with precision.Precision(CPU, torch.bfloat16).autocast():
        out = torch.nn.Linear(4, 4)(torch.randn(2, 4))
    assert out.dtype == torch.bfloat16
    with precision.Precision(CPU, None).autocast():
        assert torch.nn.Linear(4, 4)(torch.randn(2, 4)).dtype == torch.float32


def test_bf16_run_trains(tmp_path: Path) -> None:
    data = make_dataset(tmp_path, "human_unimanual_right", episodes=2, length=8)
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        result = Trainer(tiny_config(steps=30, precision="bf16"), [data], tmp_path / "run", progress=False).fit()
    finally:
        torch.set_num_threads(previous)
    assert all(torch.isfinite(torch.tensor(result.losses)))
    assert sum(result.losses[-5:]) < sum(result.losses[:5])


def test_trainer_owned_keys_reach_the_policy_config() -> None:
    config = load_preset("mxt-pretrain-smoke", ["channels_last=true", "trunk_dropout=0.25"])
    values = config.model.config.to_dict()
    assert values["channels_last"] is True and values["trunk_dropout"] == pytest.approx(0.25)
    assert load_preset("hit-smoke", ["trunk_dropout=0.3"]).model.config.to_dict()["dropout"] == pytest.approx(0.3)
    assert "trunk_dropout" not in config.to_dict()["model"]["config"]  # the top-level key says it
    with pytest.raises(ConfigError, match="top-level 'trunk_dropout'"):
        load_preset("mxt-pretrain-smoke", ["model.config.trunk_dropout=0.2"])
