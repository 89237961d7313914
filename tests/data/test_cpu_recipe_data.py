"""The CPU recipe's data options: random shifts, actions relative to the observation, validation that covers
every held-out episode."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from human2locoman.data import representation
from human2locoman.data.dataset import DataConfig, EpisodeDataset, SampleKey, idle_starts
from human2locoman.data.loader import build_loaders
from human2locoman.data.sampler import ValidationBatchSampler
from human2locoman.data.synthetic import write_dataset
from human2locoman.data.transforms import Augmentation
from human2locoman.errors import ConfigError

SIZES = {"main": (8, 16), "wrist": (8, 8)}
ROBOT = "locoman_unimanual_right"


def loaders(directory: Path, **options: object):  # type: ignore[no-untyped-def]
    data = DataConfig(**{"chunk_size": 6, "image_sizes": SIZES, "val_fraction": 0.0, "cache": "off", **options})
    return build_loaders([directory], data, batch_size=4, num_workers=0, seed=0, progress=False)


def test_random_shift_moves_the_frame_by_whole_pixels_within_the_pad() -> None:
    frame = np.random.default_rng(0).integers(0, 256, size=(12, 20, 3), dtype=np.uint8)
    shifted = [Augmentation(random_shift=2)(frame, np.random.default_rng(seed)) for seed in range(20)]
    assert all(s.shape == frame.shape for s in shifted)
    assert any(not np.array_equal(s, frame) for s in shifted)
    padded = np.pad(frame, ((2, 2), (2, 2), (0, 0)), mode="edge").astype(np.float32)
    for s in shifted:  # each is one window of the edge-padded frame
        windows = [padded[t : t + 12, u : u + 20] for t in range(5) for u in range(5)]
        assert any(np.array_equal(s, w) for w in windows)
    with pytest.raises(ConfigError, match="random_shift"):
        Augmentation(random_shift=-1)


def test_relative_chunks_are_the_actions_minus_the_observation_at_the_chunks_start(tmp_path: Path) -> None:
    write_dataset(tmp_path / "robot", ROBOT, 1, 20, image_size=(16, 32), seed=0)
    plain = loaders(tmp_path / "robot").train_dataset
    built = loaders(tmp_path / "robot", relative_actions=["eef", "body"])
    dataset, statistics, record = built.train_dataset, built.statistics, built.train_dataset.records[0]
    for t in (0, 9, 17):  # 17: the chunk runs past the end and repeats the last action
        sample = dataset[t]
        rows = np.minimum(np.arange(t, t + 6), 19)
        for name in ("eef", "body"):
            key = f"action.{name}"
            relative = record.vectors[key][rows] - record.vectors[f"obs.{name}"][t]
            expected = statistics.normalize(ROBOT, key, relative) * record.masks[key]
            np.testing.assert_allclose(sample[key].numpy(), expected, atol=1e-5)
        assert torch.equal(sample["action.gripper"], plain[t]["action.gripper"])
    fitted = statistics.get(ROBOT, "action.eef")
    chunks = [record.vectors["action.eef"][np.minimum(np.arange(t, t + 6), 19)] - record.vectors["obs.eef"][t]
              for t in range(20)]  # fmt: skip
    used = record.masks["action.eef"]
    np.testing.assert_allclose(fitted.mean[used], np.concatenate(chunks).mean(axis=0)[used], atol=1e-5)
    back = representation.from_relative(chunks[4], record.vectors["obs.eef"][4])
    np.testing.assert_allclose(back, record.vectors["action.eef"][4:10], atol=1e-6)


def test_relative_actions_config_errors() -> None:
    for bad in (["gripper"], ["eef", "eef"], "eef"):
        with pytest.raises(ConfigError, match="relative_actions"):
            DataConfig(relative_actions=bad)  # type: ignore[arg-type]


def test_validation_batches_spread_over_every_episode_and_cover_each_sample_once(tmp_path: Path) -> None:
    write_dataset(tmp_path / "robot", ROBOT, 6, 30, image_size=(16, 32), seed=0)
    built = loaders(tmp_path / "robot", val_fraction=0.5)
    dataset = built.val_dataset
    assert dataset is not None and len(dataset.records) == 3
    sampler = ValidationBatchSampler(dataset, 4, seed=0)
    batches = list(sampler)
    assert sorted(i for b in batches for i in b) == list(range(len(dataset)))
    first = [i for b in batches[:3] for i in b]
    assert {dataset.locate(i)[0] for i in first} == {0, 1, 2}, "a small budget sees every held-out episode"
    assert max(dataset.locate(i)[1] for i in first) > 10, "and frames past the start"
    assert batches == list(ValidationBatchSampler(dataset, 4, seed=0))
    assert batches != list(ValidationBatchSampler(dataset, 4, seed=1))
    assert built.val is not None and [list(map(int, b[ROBOT]["frame"])) for b in built.val][:1] != [[0, 1, 2, 3]]


def test_shift_augmentation_is_reproducible_per_sample(tmp_path: Path) -> None:
    write_dataset(tmp_path / "robot", ROBOT, 1, 20, image_size=(16, 32), seed=0)
    a = loaders(tmp_path / "robot", random_shift=2).train_dataset
    b = loaders(tmp_path / "robot", random_shift=2).train_dataset
    assert torch.equal(a[SampleKey(5, 1)]["obs.main"], b[SampleKey(5, 1)]["obs.main"])


def test_drop_idle_skips_samples_whose_chunk_never_moves(tmp_path: Path) -> None:
    write_dataset(tmp_path / "robot", ROBOT, 1, 30, image_size=(16, 32), seed=0)
    built = loaders(tmp_path / "robot")
    record = built.train_dataset.records[0]
    waiting = {key: value.copy() for key, value in record.vectors.items()}
    for key in waiting:
        if key.startswith("action.") or key == "obs.gripper":
            waiting[key][10:25] = waiting[key][10]  # the demonstration waits from frame 10 to 24, its gripper still
    opening = {**waiting, "obs.gripper": record.vectors["obs.gripper"].copy()}
    opening["obs.gripper"][10:25] = np.linspace(0.0, 1.0, 15)[:, None]
    assert not idle_starts(dataclasses.replace(record, vectors=opening), 6)[10:20].any(), "the jaw shows the phase"
    record = dataclasses.replace(record, vectors=waiting)
    idle = idle_starts(record, 6)
    assert idle[10:20].all() and not idle[:10].any() and not idle[20:27].any(), "chunks of 6 inside the wait only"
    data = DataConfig(chunk_size=6, image_sizes=SIZES, drop_idle=True)
    dataset = EpisodeDataset([record], built.statistics, data, built.train_dataset._frames)
    frames = [dataset.locate(i)[1] for i in range(len(dataset))]
    assert frames == np.flatnonzero(~idle).tolist() and 20 in frames and 15 not in frames
    assert int(dataset[10]["frame"]) == 20
    assert len(loaders(tmp_path / "robot", drop_idle=True).train_dataset) <= 30
