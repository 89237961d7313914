"""Normalisation statistics: fitted on the training split only, floored, masked, JSON round trip."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from human2locoman.data.dataset import DataConfig
from human2locoman.data.episode import write_episode
from human2locoman.data.loader import build_loaders
from human2locoman.data.statistics import Statistics
from human2locoman.data.synthetic import make_episode
from human2locoman.errors import ConfigError, DataError

ROBOT = "locoman_unimanual_right"


def write_offset_episodes(directory: Path, count: int) -> None:
    """Episodes whose body x is ``1000 * n`` for episode ``n``: any val episode in the fit shifts the mean."""
    for n in range(count):
        episode = make_episode(ROBOT, 10, image_size=(8, 16), seed=n)
        episode.proprio["body"][:, 0] = 1000.0 * n
        write_episode(directory / f"episode_{n}.hdf5", episode)


def test_statistics_are_fitted_on_the_training_split_only(tmp_path: Path) -> None:
    write_offset_episodes(tmp_path / "robot", 6)
    options = DataConfig(chunk_size=4, image_sizes={"main": (4, 8), "wrist": (4, 4)}, val_fraction=0.34)
    loaders = build_loaders([tmp_path / "robot"], options, 2, 0, 0, progress=False)
    assert loaders.val_dataset is not None
    train_offsets = [1000.0 * int(r.path.stem.split("_")[1]) for r in loaders.train_dataset.records]
    all_offsets = [1000.0 * n for n in range(6)]
    assert len(train_offsets) == 4
    mean = loaders.statistics.get(ROBOT, "obs.body").mean[0]
    assert mean == pytest.approx(np.mean(train_offsets), rel=1e-6)
    assert mean != pytest.approx(np.mean(all_offsets), rel=1e-3)
    assert loaders.statistics.get(ROBOT, "obs.body").frames == 40


def test_fit_mean_std_floor_and_masked_dims() -> None:
    rng = np.random.default_rng(0)
    first, second = rng.normal(3.0, 2.0, size=(50, 3)), rng.normal(3.0, 2.0, size=(30, 3))
    first[:, 1] = second[:, 1] = 7.0
    mask = np.array([True, True, False])
    episodes = [("e", {"obs.x": first}, {"obs.x": mask}), ("e", {"obs.x": second}, {"obs.x": mask})]
    stats = Statistics.fit(episodes, std_floor=0.05).get("e", "obs.x")
    data = np.concatenate([first, second])
    assert stats.mean[0] == pytest.approx(data[:, 0].mean(), rel=1e-5)
    assert stats.std[0] == pytest.approx(data[:, 0].std(), rel=1e-5)
    assert stats.mean[1] == pytest.approx(7.0) and stats.std[1] == pytest.approx(0.05)
    assert stats.mean[2] == 0.0 and stats.std[2] == 1.0
    assert stats.frames == 80


def test_a_dim_used_by_any_episode_is_fitted() -> None:
    values = np.arange(8, dtype=float).reshape(4, 2) + 10.0
    episodes = [
        ("e", {"action.y": values}, {"action.y": np.array([True, False])}),
        ("e", {"action.y": values}, {"action.y": np.array([False, True])}),
    ]
    stats = Statistics.fit(episodes).get("e", "action.y")
    np.testing.assert_allclose(stats.mean, values.mean(axis=0))


def test_normalize_denormalize_round_trip() -> None:
    values = np.random.default_rng(1).normal(size=(20, 4))
    stats = Statistics.fit([("e", {"obs.x": values}, {"obs.x": np.ones(4, bool)})])
    normalised = stats.normalize("e", "obs.x", values)
    np.testing.assert_allclose(normalised.mean(axis=0), 0.0, atol=1e-5)
    np.testing.assert_allclose(normalised.std(axis=0), 1.0, atol=1e-4)
    np.testing.assert_allclose(stats.denormalize("e", "obs.x", normalised), values, atol=1e-5)
    with pytest.raises(ConfigError, match=r"obs\.missing"):
        stats.get("e", "obs.missing")


def test_json_round_trip_and_files(tmp_path: Path) -> None:
    values = np.random.default_rng(2).normal(size=(10, 3))
    stats = Statistics.fit([("human_bimanual", {"obs.x": values}, {"obs.x": np.ones(3, bool)})], std_floor=0.02)
    back = Statistics.from_json(stats.to_json())
    assert back.to_dict() == stats.to_dict() and back.std_floor == 0.02
    path = tmp_path / "statistics.json"
    stats.save(path)
    assert json.loads(path.read_text())["format"] == "h2l-statistics"
    loaded = Statistics.load(path)
    np.testing.assert_array_equal(loaded.get("human_bimanual", "obs.x").std, stats.get("human_bimanual", "obs.x").std)
    assert [p.name for p in tmp_path.iterdir()] == ["statistics.json"]


def test_bad_statistics_files_raise_data_errors(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="not found"):
        Statistics.load(tmp_path / "missing.json")
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    with pytest.raises(DataError, match=r"broken\.json: not valid JSON"):
        Statistics.load(broken)
    wrong = tmp_path / "wrong.json"
    raw = {"format": "h2l-statistics", "version": 1, "embodiments": {"e": {"obs.x": {"mean": [0.0], "std": [0.0]}}}}
    wrong.write_text(json.dumps(raw))
    with pytest.raises(DataError, match=r"wrong.json:embodiments.e.obs.x"):
        Statistics.load(wrong)
    raw["embodiments"] = {"e": {"obs.x": {"mean": [0.0], "std": [0.0], "frames": 1}}}
    wrong.write_text(json.dumps(raw))
    with pytest.raises(DataError, match="std > 0"):
        Statistics.load(wrong)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(DataError, match="not a statistics file"):
        Statistics.load(other)


def test_given_statistics_replace_fitting(tmp_path: Path) -> None:
    write_offset_episodes(tmp_path / "robot", 3)
    options = DataConfig(chunk_size=4, image_sizes={"main": (4, 8), "wrist": (4, 4)}, val_fraction=0.0)
    fitted = build_loaders([tmp_path / "robot"], options, 2, 0, 0, progress=False)
    raw = fitted.statistics.to_dict()
    raw["embodiments"][ROBOT]["obs.body"]["mean"][0] += 500.0
    given = Statistics.from_dict(raw)
    loaders = build_loaders([tmp_path / "robot"], options, 2, 0, 0, statistics=given, progress=False)
    assert loaders.statistics is given
    std = given.get(ROBOT, "obs.body").std[0]
    shift = fitted.train_dataset[5]["obs.body"][0] - loaders.train_dataset[5]["obs.body"][0]
    assert float(shift) == pytest.approx(500.0 / std, rel=1e-4)
    del raw["embodiments"][ROBOT]["obs.eef"]
    with pytest.raises(ConfigError, match=r"obs\.eef"):
        build_loaders([tmp_path / "robot"], options, 2, 0, 0, statistics=Statistics.from_dict(raw), progress=False)
