"""The decoded-frame cache: values, reuse, invalidation, atomic builds, bad frames."""

from __future__ import annotations

import json
import logging
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
import torch

from human2locoman.data import frame_cache
from human2locoman.data.dataset import DataConfig
from human2locoman.data.episode import EpisodeFile, write_episode
from human2locoman.data.frame_cache import CachedFrames, CacheSource, open_frame_cache
from human2locoman.data.loader import build_loaders
from human2locoman.data.synthetic import make_episode, write_dataset
from human2locoman.data.transforms import resize
from human2locoman.embodiments import default_registry
from human2locoman.errors import DataError

ROBOT = "locoman_unimanual_right"
SIZE = (8, 16)


def write(directory: Path, episodes: int = 2, seed: int = 0) -> list[Path]:
    return write_dataset(directory, ROBOT, episodes, 12, image_size=(16, 32), seed=seed)


def sources(paths: list[Path]) -> list[CacheSource]:
    out = []
    for path in paths:
        with EpisodeFile(path) as episode:
            out.append(CacheSource(path, episode.source_signature(), episode.length))
    return out


def build(cache_dir: Path, paths: list[Path], **options: bool) -> frame_cache.FrameCache:
    return open_frame_cache(
        cache_dir, "main", SIZE, sources(paths), registry=default_registry(), progress=False, **options
    )


def test_cached_frames_equal_decode_and_resize(tmp_path: Path) -> None:
    paths = write(tmp_path / "robot")
    cache = build(tmp_path / "cache", paths)
    frames = CachedFrames([cache])
    for path in paths:
        with EpisodeFile(path) as episode:
            for t in (0, 5, 11):
                expected = resize(episode.image("main", t), SIZE)
                cached = frames.frame(path, t)
                assert cached.shape == (*SIZE, 3) and cached.dtype == np.uint8
                np.testing.assert_array_equal(cached, expected)
    array = np.load(cache.array_path, mmap_mode="r")
    assert array.shape == (24, *SIZE, 3)


def test_cache_is_built_once_and_reused(tmp_path: Path) -> None:
    paths = write(tmp_path / "robot")
    first = build(tmp_path / "cache", paths)
    stamp = first.manifest_path.stat().st_mtime_ns
    second = build(tmp_path / "cache", paths)
    assert second.array_path == first.array_path
    assert second.manifest_path.stat().st_mtime_ns == stamp
    assert sorted(p.name for p in (tmp_path / "cache").glob("*.npy")) == [first.array_path.name]


def test_cache_is_rebuilt_when_a_source_changes(tmp_path: Path) -> None:
    paths = write(tmp_path / "robot")
    first = build(tmp_path / "cache", paths)
    write_episode(paths[1], make_episode(ROBOT, 12, image_size=(16, 32), seed=99))
    second = build(tmp_path / "cache", paths)
    assert second.array_path != first.array_path and not first.array_path.exists()
    with EpisodeFile(paths[1]) as episode:
        np.testing.assert_array_equal(CachedFrames([second]).frame(paths[1], 3), resize(episode.image("main", 3), SIZE))
    third = build(tmp_path / "cache", paths[:1])
    assert third.array_path != second.array_path and list(third.starts) == paths[:1]


def test_killed_build_leaves_no_half_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    paths = write(tmp_path / "robot")
    cache_dir = tmp_path / "cache"
    good = build(cache_dir, paths)
    manifest = good.manifest_path.read_text()
    write_episode(paths[0], make_episode(ROBOT, 12, image_size=(16, 32), seed=5))
    calls = []

    def interrupted(*args: object) -> None:
        calls.append(args)
        raise KeyboardInterrupt

    monkeypatch.setattr(frame_cache, "_decode_episode", interrupted)
    with pytest.raises(KeyboardInterrupt):
        build(cache_dir, paths)
    assert calls
    assert good.manifest_path.read_text() == manifest
    assert sorted(p.name for p in cache_dir.iterdir() if not p.name.endswith(".lock")) == sorted(
        [good.array_path.name, good.manifest_path.name]
    )
    monkeypatch.undo()
    rebuilt = build(cache_dir, paths)
    assert json.loads(rebuilt.manifest_path.read_text())["array"] == rebuilt.array_path.name != good.array_path.name


def test_undecodable_frame_names_the_file_or_is_skipped(tmp_path: Path) -> None:
    paths = write(tmp_path / "robot", episodes=3)
    with h5py.File(paths[1], "r+") as f:
        f["observations/images/main"][4] = np.frombuffer(b"definitely not a jpeg", dtype=np.uint8)
    with pytest.raises(DataError, match=r"episode_1\.hdf5"):
        build(tmp_path / "cache", paths)
    cache = build(tmp_path / "cache", paths, skip_bad=True)
    assert list(cache.failed) == [paths[1]] and sorted(cache.starts) == [paths[0], paths[2]]
    assert build(tmp_path / "cache", paths, skip_bad=True).failed == cache.failed


def test_loader_reuses_cache_and_matches_decoding(tmp_path: Path) -> None:
    directory = tmp_path / "robot"
    write(directory)
    options = DataConfig(chunk_size=4, image_sizes={"main": SIZE, "wrist": (8, 8)}, val_fraction=0.0)
    cached = build_loaders([directory], options, 2, 0, 0, progress=False)
    manifests = sorted((directory / ".h2l_cache").glob("*.json"))
    assert [p.name for p in manifests] == ["main_8x16.json", "wrist_8x8.json"]
    stamps = [p.stat().st_mtime_ns for p in manifests]
    again = build_loaders([directory], options, 2, 0, 0, progress=False)
    assert [p.stat().st_mtime_ns for p in manifests] == stamps
    options = replace(options, cache="off")
    decoded = build_loaders([directory], options, 2, 0, 0, progress=False)
    for index in (0, 13, 23):
        a, b, c = cached.train_dataset[index], again.train_dataset[index], decoded.train_dataset[index]
        for key in a:
            assert torch.equal(a[key], c[key]) and torch.equal(a[key], b[key]), key


def test_cache_dir_option_and_skip_bad_in_the_loader(tmp_path: Path) -> None:
    directory = tmp_path / "robot"
    paths = write(directory, episodes=3)
    with h5py.File(paths[2], "r+") as f:
        f["observations/images/wrist"][0] = np.frombuffer(b"garbage", dtype=np.uint8)
    options = DataConfig(
        chunk_size=4, image_sizes={"main": SIZE, "wrist": (8, 8)}, val_fraction=0.0, cache_dir=tmp_path / "elsewhere"
    )
    with pytest.raises(DataError, match=r"episode_2\.hdf5"):
        build_loaders([directory], options, 2, 0, 0, progress=False)
    options = replace(options, skip_bad=True)
    loaders = build_loaders([directory], options, 2, 0, 0, progress=False)
    assert [r.path for r in loaders.train_dataset.records] == paths[:2]
    assert not (directory / ".h2l_cache").exists()
    assert len(list((tmp_path / "elsewhere").glob("robot-*/*.json"))) == 2


def test_unwritable_cache_dir_falls_back_to_decoding(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    directory = tmp_path / "robot"
    write(directory, episodes=1)
    (tmp_path / "file.txt").write_text("a file, not a directory")
    options = DataConfig(
        chunk_size=4, image_sizes={"main": SIZE, "wrist": (8, 8)}, val_fraction=0.0, cache_dir=tmp_path / "file.txt"
    )
    with caplog.at_level(logging.WARNING):
        loaders = build_loaders([directory], options, 2, 0, 0, progress=False)
    assert any("decoding frames per sample" in message for message in caplog.messages)
    options = replace(options, cache="off")
    decoded = build_loaders([directory], options, 2, 0, 0, progress=False)
    assert torch.equal(loaders.train_dataset[3]["obs.main"], decoded.train_dataset[3]["obs.main"])


def test_runs_on_different_embodiments_of_a_directory_share_its_cache(tmp_path: Path) -> None:
    directory = tmp_path / "mixed"
    for n, embodiment in enumerate(("human_bimanual", ROBOT, ROBOT)):
        write_episode(directory / f"episode_{n}.hdf5", make_episode(embodiment, 12, image_size=(16, 32), seed=n))
    options = DataConfig(chunk_size=4, image_sizes={"main": SIZE, "wrist": (8, 8)}, val_fraction=0.0)
    human = build_loaders([directory], options, 2, 0, 0, embodiments=["human_bimanual"], progress=False)
    manifest = directory / ".h2l_cache" / "main_8x16.json"
    stamp = manifest.stat().st_mtime_ns
    assert len(json.loads(manifest.read_text())["episodes"]) == 3
    assert not (directory / ".h2l_cache" / "wrist_8x8.json").exists()
    robot = build_loaders([directory], options, 2, 0, 0, embodiments=[ROBOT], progress=False)
    assert manifest.stat().st_mtime_ns == stamp
    assert [r.embodiment for r in human.train_dataset.records] == ["human_bimanual"]
    assert [r.path.name for r in robot.train_dataset.records] == ["episode_1.hdf5", "episode_2.hdf5"]
    assert robot.train_dataset[15]["obs.wrist"].shape == (3, 8, 8)
