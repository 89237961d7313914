"""Batches of one embodiment, dataset weights, fixed validation order, determinism across workers."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import torch

from human2locoman.data.dataset import DataConfig, SampleKey
from human2locoman.data.episode import write_episode
from human2locoman.data.loader import build_loaders
from human2locoman.data.sampler import EmbodimentBatchSampler, EmbodimentCollate, SequentialBatchSampler
from human2locoman.data.synthetic import make_episode, write_dataset
from human2locoman.errors import ConfigError

ROBOT = "locoman_unimanual_right"
HUMAN = "human_bimanual"


def config(**overrides: object) -> DataConfig:
    options: dict[str, object] = {
        "chunk_size": 4,
        "image_sizes": {"main": (8, 16), "wrist": (8, 8)},
        "val_fraction": 0.0,
    }
    options.update(overrides)
    return DataConfig(**options)


def mixed_directory(directory: Path, robots: int = 2, humans: int = 2, length: int = 10) -> Path:
    """One directory holding both embodiments: humans first, then robots."""
    for n in range(humans + robots):
        embodiment = HUMAN if n < humans else ROBOT
        write_episode(directory / f"episode_{n}.hdf5", make_episode(embodiment, length, image_size=(8, 16), seed=n))
    return directory


def assert_same_batches(a: list[dict], b: list[dict]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert list(x) == list(y)
        for embodiment in x:
            assert x[embodiment].keys() == y[embodiment].keys()
            for key in x[embodiment]:
                assert torch.equal(x[embodiment][key], y[embodiment][key]), (embodiment, key)


def test_batches_hold_one_embodiment_from_mixed_directories(tmp_path: Path) -> None:
    first = mixed_directory(tmp_path / "mixed")
    second = tmp_path / "robot"
    write_dataset(second, ROBOT, 1, 10, image_size=(8, 16))
    loaders = build_loaders([first, second], config(), 4, 0, 0, progress=False)
    names = [r.embodiment for r in loaders.train_dataset.records]
    seen: Counter[str] = Counter()
    for _ in range(3):
        for batch in loaders.train:
            assert len(batch) == 1
            ((embodiment, tensors),) = batch.items()
            assert {names[int(e)] for e in tensors["episode"]} == {embodiment}
            assert tensors["obs.main"].shape == (4, 3, 8, 16)
            assert ("obs.wrist" in tensors) == (embodiment == ROBOT)
            seen[embodiment] += 1
    assert set(seen) == {ROBOT, HUMAN}


def test_dataset_weights_set_the_share_of_each_directory(tmp_path: Path) -> None:
    small, large = tmp_path / "small", tmp_path / "large"
    write_dataset(small, ROBOT, 1, 10, image_size=(8, 16))
    write_dataset(large, HUMAN, 4, 10, image_size=(8, 16))
    options = config(dataset_weights=(3.0, 1.0))
    dataset = build_loaders([small, large], options, 4, 0, 0, progress=False).train_dataset
    directory = np.array([r.directory for r in dataset.records])
    episode = dataset.sample_episodes()
    weighted = EmbodimentBatchSampler(dataset, 4, seed=0, weights=options.dataset_weights)
    uniform = EmbodimentBatchSampler(dataset, 4, seed=0)
    for sampler, expected in ((weighted, 0.75), (uniform, 0.2)):
        picks = [key.index for _ in range(40) for batch in sampler for key in batch]
        share = np.mean(directory[episode[picks]] == 0)
        assert abs(share - expected) < 0.08, (share, expected)
    with pytest.raises(ConfigError, match="dataset_weights"):
        EmbodimentBatchSampler(dataset, 4, weights=(1.0,))


def test_sampler_epochs_are_seeded_and_distinct(tmp_path: Path) -> None:
    directory = mixed_directory(tmp_path / "mixed")
    dataset = build_loaders([directory], config(), 4, 0, 0, progress=False).train_dataset
    sampler = EmbodimentBatchSampler(dataset, 4, seed=7)
    epoch0, epoch1 = list(sampler), list(sampler)
    assert len(epoch0) == len(sampler) == len(dataset) // 4
    assert {k.epoch for b in epoch0 for k in b} == {0} and {k.epoch for b in epoch1 for k in b} == {1}
    assert [k.index for b in epoch0 for k in b] != [k.index for b in epoch1 for k in b]
    sampler.set_epoch(1)
    assert list(sampler) == epoch1
    assert list(EmbodimentBatchSampler(dataset, 4, seed=7)) == epoch0
    assert list(EmbodimentBatchSampler(dataset, 4, seed=8)) != epoch0


def test_sequential_sampler_visits_each_sample_once_in_fixed_order(tmp_path: Path) -> None:
    directory = mixed_directory(tmp_path / "mixed", length=7)
    dataset = build_loaders([directory], config(), 4, 0, 0, progress=False).train_dataset
    sampler = SequentialBatchSampler(dataset, 4)
    batches = list(sampler)
    assert batches == list(sampler)
    assert sorted(i for b in batches for i in b) == list(range(len(dataset)))
    names = [dataset.records[dataset.locate(i)[0]].embodiment for i in range(len(dataset))]
    assert all(len({names[i] for i in b}) == 1 and len(b) <= 4 for b in batches)


def test_sample_does_not_depend_on_its_batch(tmp_path: Path) -> None:
    directory = mixed_directory(tmp_path / "mixed")
    options = config(color_jitter=0.3, random_crop=0.8)
    dataset = build_loaders([directory], options, 4, 0, 0, progress=False).train_dataset
    collate = EmbodimentCollate(dataset)
    robots = [i for i in range(len(dataset)) if dataset.records[dataset.locate(i)[0]].embodiment == ROBOT]
    target = SampleKey(robots[3], 2)
    alone = collate([dataset[target]])
    with_one = collate([dataset[SampleKey(robots[0], 2)], dataset[target]])
    with_other = collate([dataset[target], dataset[SampleKey(robots[-1], 0)], dataset[SampleKey(robots[5], 9)]])
    for key, value in alone[ROBOT].items():
        assert torch.equal(value[0], with_one[ROBOT][key][1]), key
        assert torch.equal(value[0], with_other[ROBOT][key][0]), key


def test_identical_batches_for_zero_and_two_workers(tmp_path: Path) -> None:
    directory = mixed_directory(tmp_path / "mixed")
    options = config(color_jitter=0.3, random_crop=0.8, val_fraction=0.5)
    runs = []
    for workers in (0, 2):
        loaders = build_loaders([directory], options, 4, workers, 11, progress=False)
        assert loaders.val is not None
        train = [batch for _ in range(2) for batch in loaders.train]
        val = list(loaders.val)
        runs.append((train, val))
    assert_same_batches(runs[0][0], runs[1][0])
    assert_same_batches(runs[0][1], runs[1][1])
    first_epoch = runs[0][0][: len(runs[0][0]) // 2]
    second_epoch = runs[0][0][len(runs[0][0]) // 2 :]
    assert any(
        list(a) != list(b) or not torch.equal(next(iter(a.values()))["obs.main"], next(iter(b.values()))["obs.main"])
        for a, b in zip(first_epoch, second_epoch, strict=True)
    )
