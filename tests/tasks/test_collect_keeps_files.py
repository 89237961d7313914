"""``collect`` never replaces a file in its output folder: an unreadable episode is moved aside, numbering goes on."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from conftest import staged_outcomes

from human2locoman.data.episode import read_episode, write_episode
from human2locoman.data.synthetic import make_episode
from human2locoman.tasks.collect import CollectConfig, EpisodeOutcome, collect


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


def test_the_dart_noise_gets_more_tries_per_demonstration(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """At a yield of one seed in five (the bimanual DART yield is 18 %), 3 tries per wanted demonstration fall
    short and 10 do not."""
    from dataclasses import replace

    from human2locoman.tasks import collect as collect_module
    from human2locoman.tasks.base import TaskResult

    def one_in_five(config: CollectConfig, stage: Path, seeds: list[int]) -> Iterator[EpisodeOutcome]:
        for outcome in staged_outcomes(config, stage, seeds):
            if outcome.seed % 5:
                yield replace(outcome, result=TaskResult(("grasp",), np.zeros((4, 1), dtype=bool), "missed"), path=None)
            else:
                yield outcome

    monkeypatch.setattr(collect_module, "_outcomes", one_in_five)
    clean = collect(CollectConfig(episodes=4, out=tmp_path / "clean", progress=False))
    noisy = collect(CollectConfig(episodes=4, out=tmp_path / "noisy", action_noise=0.01, progress=False))
    assert len(clean) == 3 * 4 and sum(e["success"] for e in clean) == 3
    assert sum(e["success"] for e in noisy) == 4 and len(noisy) == 16
