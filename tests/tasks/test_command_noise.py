"""DART noise of scripted collection: smooth, seeded, only on the active arms' end-effector positions, and the
episode records the clean command."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from human2locoman.data.episode import EpisodeFile
from human2locoman.errors import ConfigError
from human2locoman.tasks.collect import CollectConfig, CommandNoise, Demonstrator


def test_noise_is_seeded_smooth_of_the_asked_size_and_only_on_active_eef_positions() -> None:
    command = np.arange(20, dtype=np.float64)
    noise = CommandNoise(0.01, ("right",), fps=30.0, seed=4)
    series = np.array([noise(command) - command for _ in range(6000)])
    again = CommandNoise(0.01, ("right",), fps=30.0, seed=4)
    np.testing.assert_array_equal(series[:50], [again(command) - command for _ in range(50)])
    moved = np.flatnonzero(np.abs(series).max(axis=0) > 0)
    assert moved.tolist() == [6, 7, 8]
    assert 0.006 < series[:, 6:9].std() < 0.014
    step, size = np.abs(np.diff(series[:, 6:9], axis=0)).mean(), np.abs(series[:, 6:9]).mean()
    assert step < size / 2, "smooth: a step moves far less than white noise's (~1.4 x its size)"
    both = CommandNoise(0.01, ("right", "left"), fps=30.0, seed=4)
    assert np.flatnonzero(both(command) - command).tolist() == [6, 7, 8, 12, 13, 14]


def test_collect_rejects_a_bad_noise_size(tmp_path: Path) -> None:
    for bad in (-0.01, 0.2, float("nan")):
        with pytest.raises(ConfigError, match="action-noise"):
            CollectConfig(action_noise=bad, out=tmp_path)


def test_a_noisy_demonstration_records_the_clean_commands_and_executes_perturbed_ones(tmp_path: Path) -> None:
    """The operator's commands do not depend on the noise, so a noisy and a clean demonstration of one seed record
    the same actions, while the robot's observed path differs. Noise makes some demonstrations fail (measured:
    40 of 76 seeds succeed at 1 cm), so the first seed whose noisy demonstration succeeds is compared."""
    makers = {
        noise: Demonstrator(
            CollectConfig(task="toy_collection", body="locoman", out=tmp_path, action_noise=noise, progress=False),
            stage_dir=tmp_path / f"stage-{noise}",
        )
        for noise in (0.01, 0.0)
    }
    try:
        for seed in range(100_002, 100_010):
            noisy = makers[0.01].run(seed)
            if noisy.path is not None:
                clean = makers[0.0].run(seed)
                break
        else:
            pytest.fail("no noisy demonstration succeeded in 8 seeds")
    finally:
        for maker in makers.values():
            maker.close()
    assert clean.path is not None
    streams = []
    for path in (noisy.path, clean.path):
        with EpisodeFile(path) as episode:
            proprio, actions, _, _ = episode.vectors()
        streams.append((proprio["eef"][:, :3], actions["eef"][:, :3]))
    length = min(len(streams[0][1]), len(streams[1][1]))
    np.testing.assert_allclose(streams[0][1][:length], streams[1][1][:length], atol=1e-3)
    assert np.abs(streams[0][0][:length] - streams[1][0][:length]).max() > 0.004
