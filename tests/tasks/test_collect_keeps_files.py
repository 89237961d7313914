"""``collect`` never replaces a file in its output folder: an unreadable episode is moved aside, numbering goes on."""

from __future__ import annotations

from pathlib import Path

import pytest

from human2locoman.data.episode import read_episode, write_episode
from human2locoman.data.synthetic import make_episode
from human2locoman.tasks.collect import CollectConfig, collect


@pytest.mark.usefixtures("fake_demonstrations")
def test_an_unreadable_episode_is_moved_aside_and_the_new_one_numbered_in_its_place(tmp_path: Path) -> None:
    out = tmp_path / "episodes"
    good = write_episode(out / "episode_0.hdf5", make_episode("human_unimanual_right", 4, seed=100))
    kept = good.read_bytes()
    truncated = kept[: len(kept) // 3]
    (out / "episode_1.hdf5").write_bytes(truncated)
    entries = collect(CollectConfig(episodes=2, out=out, seed=7, progress=False))
    assert [e["file"] for e in entries] == ["episode_1.hdf5", "episode_2.hdf5"]
    assert (out / "episode_0.hdf5").read_bytes() == kept
    assert int(read_episode(out / "episode_1.hdf5").metadata["seed"]) == 7
    [aside] = out.glob("episode_1.hdf5.unreadable-*")
    assert aside.read_bytes() == truncated
