"""Presets reproduce the paper's appendix tables; --set overrides; unknown keys are named."""

from __future__ import annotations

import functools
import json
import shutil
from pathlib import Path

import pytest

from human2locoman.data.dataset import DataConfig
from human2locoman.errors import ConfigError
from human2locoman.policy.hit.config import HITConfig
from human2locoman.training import presets
from human2locoman.training.config import apply_overrides, load_yaml, train_config
from human2locoman.training.presets import deep_merge, describe, generated, list_presets, load_preset, resolve

# Paper Table GlobalTrain: (batch size, training steps, chunk size) per task.
PAPER_TASKS = {
    "toy_collection": (16, 60000, 60),
    "shoe_rack_unimanual": (24, 80000, 180),
    "shoe_rack_bimanual": (24, 100000, 120),
    "scooping": (24, 100000, 120),
    "pouring": (24, 80000, 180),
}
# Paper appendix: lr 1e-4 pretraining, 5e-5 finetuning / scratch, 2e-5 HIT; trunk dropout 0.4 pretraining
# (0.5 scooping), 0.1 otherwise.
VARIANTS = {
    "mxt-pretrain": ("mxt", 1e-4, 0.4, ["human"]),
    "mxt-finetune": ("mxt", 5e-5, 0.1, ["locoman"]),
    "mxt-scratch": ("mxt", 5e-5, 0.1, ["locoman"]),
    "hit": ("hit", 2e-5, 0.1, ["locoman"]),
    "hpt": ("hpt", 5e-5, 0.1, ["locoman"]),
    "mxt_agg": ("mxt_agg", 5e-5, 0.1, ["locoman"]),
}


@pytest.mark.parametrize("task", sorted(PAPER_TASKS))
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_preset_matches_paper_table(task: str, variant: str) -> None:
    config = load_preset(f"{variant}-{task}")
    batch, steps, chunk = PAPER_TASKS[task]
    model, lr, dropout, embodiments = VARIANTS[variant]
    if variant == "mxt-pretrain" and task == "scooping":
        dropout = 0.5
    assert (config.batch_size, config.steps, config.data.chunk_size) == (batch, steps, chunk)
    assert config.model.name == model
    assert config.optimizer.lr == pytest.approx(lr)
    assert config.optimizer.weight_decay == pytest.approx(1e-4)
    assert config.trunk_dropout == pytest.approx(dropout)
    assert config.embodiments == embodiments


def test_every_listed_preset_loads_and_bases_are_hidden() -> None:
    names = list_presets()
    assert not any(n.startswith("_") for n in names)
    assert {"mxt-pretrain-quick", "mxt-finetune-quick", "mxt-scratch-quick", "hit-quick"} <= set(names)
    assert any(n.endswith("-smoke") for n in names)
    for name in names:
        assert load_preset(name).steps > 0


def test_set_overrides_are_yaml_scalars() -> None:
    config = load_preset(
        "mxt-scratch-toy_collection",
        ["optimizer.lr=1e-3", "steps=7", "channels_last=true", "embodiments=[locoman_bimanual]", "data.chunk_size=5"],
    )
    assert config.optimizer.lr == pytest.approx(1e-3)
    assert config.steps == 7
    assert config.channels_last is True
    assert config.embodiments == ["locoman_bimanual"]
    assert config.data.chunk_size == 5


@pytest.mark.parametrize(
    ("override", "expected"),
    [("optimizer.lrr=1", "optimizer.lrr"), ("stepz=3", "stepz"), ("init.path=x", "init.path")],
)
def test_unknown_key_is_named_with_the_valid_ones(override: str, expected: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_preset("mxt-scratch-toy_collection", [override])
    message = str(info.value)
    assert expected in message
    assert "valid keys" in message
    assert "\n" not in message


@pytest.mark.parametrize(
    "override",
    [
        "steps=-1",
        "precision=fp16",
        "device=tpu",
        "optimizer.lr=0",
        "trunk_dropout=1.5",
        "batch_size=x",
        "replan_every=0",
    ],
)
def test_bad_values_raise_config_error(override: str) -> None:
    with pytest.raises(ConfigError):
        load_preset("mxt-scratch-toy_collection", [override])


def test_malformed_override_and_unknown_preset() -> None:
    with pytest.raises(ConfigError, match="key=value"):
        apply_overrides({}, ["steps"])
    with pytest.raises(ConfigError, match="unknown preset 'mxt-nope'"):
        load_preset("mxt-nope")


def test_extends_merges_in_order_and_round_trips() -> None:
    raw = resolve("mxt-pretrain-scooping")
    assert "extends" not in raw
    assert deep_merge({"a": {"b": 1, "c": 2}}, {"a": {"c": 3}}) == {"a": {"b": 1, "c": 3}}
    for name in list_presets():  # the preset's own keys (as older checkpoints hold them) or every key, as JSON
        config = train_config(resolve(name))
        assert train_config(json.loads(json.dumps(config.to_dict()))) == config, name


def test_data_and_policy_configs_are_typed_and_resolved_when_the_preset_loads() -> None:
    config = load_preset("hit-smoke", ["trunk_dropout=0.3", "data.relative_actions=[eef]"])
    assert isinstance(config.data, DataConfig) and config.data.relative_actions == ("eef",)
    assert isinstance(config.model.config, HITConfig) and config.model.config.dropout == pytest.approx(0.3)
    with pytest.raises(ConfigError, match=r"unknown config key 'model\.config\.hiden_dim'"):
        load_preset("mxt-scratch-smoke", ["model.config.hiden_dim=3"])
    with pytest.raises(ConfigError, match=r"data\.chunk_size must be a positive integer"):
        load_preset("mxt-scratch-smoke", ["data.chunk_size=0"])


def test_yaml_reads_exponent_floats() -> None:
    assert load_yaml("lr: 1e-4\nn: 3") == {"lr": pytest.approx(1e-4), "n": 3}


def test_model_x_family_presets_are_generated_from_their_parts() -> None:
    grid = generated()
    assert list_presets() == sorted(grid)  # every listed preset is generated: none is committed by hand
    assert len(grid) == len(VARIANTS) * (len(PAPER_TASKS) + 2)  # each model: the tasks, quick, smoke
    for name, spec in grid.items():
        parts = [resolve(part) for part in spec["extends"]]
        assert spec["extends"][0] == "_base" and spec["extends"][1].startswith("_stage_"), name
        expected = functools.reduce(deep_merge, parts, {})
        own = {k: v for k, v in spec.items() if k != "extends"}
        assert resolve(name) == deep_merge(expected, own), name
        assert describe(name) == spec["description"] and spec["description"], name
    assert grid["mxt-pretrain-scooping"]["trunk_dropout"] == 0.5
    assert grid["mxt_agg-quick"]["extends"][-1] == "_quick_mxt"


def test_a_preset_file_of_ones_own_extends_the_generated_ones(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    folder = tmp_path / "presets"
    shutil.copytree(Path(str(presets._folder())), folder)
    (folder / "my-run.yaml").write_text("extends: [mxt-scratch-smoke]\nsteps: 3\ndata: {chunk_size: 5}\n")
    (folder / "hit-smoke.yaml").write_text("extends: [mxt-scratch-smoke]\ndescription: mine\n")
    monkeypatch.setattr(presets, "_folder", lambda: folder)
    assert "my-run" in list_presets() and list_presets().count("hit-smoke") == 1
    config = load_preset("my-run", ["batch_size=2"])
    assert (config.steps, config.data.chunk_size, config.batch_size, config.model.name) == (3, 5, 2, "mxt")
    assert describe("hit-smoke") == "mine" and load_preset("hit-smoke").model.name == "mxt"  # a file wins
