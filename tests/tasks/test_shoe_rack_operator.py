"""The scripted shoe-rack demonstrators: tap shoes into line through the teleoperation path (human: eq. 3;
LocoMan: eq. 1, safety filter and whole-body controller)."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman.tasks.collect import CollectConfig, Demonstrator
from human2locoman.tasks.operators.rigs import LeaningRig

HUMAN_SEEDS, HUMAN_AT_LEAST = (0, 1, 2, 3, 4, 5), 5
"""The human's bimanual demonstrations must succeed on at least 5 of seeds 0-5. Measured with the loop of ``h2l
collect`` without images on AMD (EPYC): 20/20 (seeds 0-19); on Intel (benchmarks/RESULTS.md): 20/20 (0-19)."""
ROBOT_SEEDS = {"unimanual-right": (3, 4, 5, 6), "unimanual-left": (7, 8, 9, 10), "bimanual": (2, 3, 4, 5)}
ROBOT_AT_LEAST = 3
"""LocoMan's must succeed on at least 3 of each mode's 4 seeds. Measured with this loop on AMD (EPYC): 20/20 in
each mode (seeds 0-19); on Intel (benchmarks/RESULTS.md): right 25/25, left 20/20, bimanual 30/30."""


@pytest.fixture
def demonstrator():  # type: ignore[no-untyped-def]
    """Scripted-collection demonstrators (no recorder) of the shoe rack, closed after the test."""
    made = []

    def make(mode: str) -> Demonstrator:
        made.append(Demonstrator(CollectConfig(task="shoe_rack", body="human", mode=mode, progress=False)))
        return made[-1]

    yield make
    for demonstrator in made:
        demonstrator.close()


def test_bimanual_operator_taps_the_shoe_into_line_and_replays(demonstrator, succeed_at_least) -> None:  # type: ignore[no-untyped-def]
    bimanual = demonstrator("bimanual")
    outcomes = {seed: bimanual.run(seed) for seed in HUMAN_SEEDS}
    succeed_at_least({seed: o.result for seed, o in outcomes.items()}, HUMAN_AT_LEAST)
    first = outcomes[HUMAN_SEEDS[0]]
    again = bimanual.run(HUMAN_SEEDS[0])
    assert again.steps == first.steps and np.array_equal(again.result.flags, first.result.flags)


@pytest.mark.parametrize("mode", ["unimanual-right", "unimanual-left"])
def test_robot_operator_pushes_taps_and_moves_to_the_lower_level(
    scenes, demonstrate, succeed_at_least, mode: str
) -> None:  # type: ignore[no-untyped-def]
    task, env = scenes("shoe_rack", "locoman", mode)
    demonstrations = {seed: demonstrate(task, env, seed) for seed in ROBOT_SEEDS[mode]}
    done = succeed_at_least({seed: d.result for seed, d in demonstrations.items()}, ROBOT_AT_LEAST)
    inward = 1.0 if mode == "unimanual-right" else -1.0
    for seed in done:
        result, operator = demonstrations[seed].result, demonstrations[seed].operator
        torso = demonstrations[seed].commands[:, :6]
        assert result.score == 5 and isinstance(operator.rig, LeaningRig) and not operator.jobs, seed
        assert torso[:, 0].max() > 0.02 and (inward * torso[:, 5]).max() > 0.05, seed  # leans in and turns inward
        flags = result.flags.astype(int)
        assert np.all(np.diff(flags, axis=0) >= 0), seed
        assert flags[:, 0].argmax() < flags[:, 2].argmax() < flags[:, 3].argmax(), seed


def test_robot_bimanual_operator_taps_the_shoe_into_line_with_its_pair(scenes, demonstrate, succeed_at_least) -> None:  # type: ignore[no-untyped-def]
    task, env = scenes("shoe_rack", "locoman", "bimanual")
    demonstrations = {seed: demonstrate(task, env, seed) for seed in ROBOT_SEEDS["bimanual"]}
    for seed in succeed_at_least({seed: d.result for seed, d in demonstrations.items()}, ROBOT_AT_LEAST):
        done, torso = demonstrations[seed], demonstrations[seed].commands[:, :6]
        assert done.result.score == 3, seed
        assert not done.operator.jobs and np.allclose(torso, torso[0]), seed  # kneeling, the torso holds its reset pose
