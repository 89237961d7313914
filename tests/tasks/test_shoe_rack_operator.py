"""The scripted shoe-rack demonstrators: tap shoes into line through the teleoperation path (human: eq. 3;
LocoMan: eq. 1, safety filter and whole-body controller)."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman.tasks.collect import CollectConfig, Demonstrator
from human2locoman.tasks.operators.shoe_rack import LeaningRig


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


def test_bimanual_operator_taps_the_shoe_into_line_and_replays(demonstrator) -> None:  # type: ignore[no-untyped-def]
    bimanual = demonstrator("bimanual")
    outcomes = [bimanual.run(seed) for seed in (1, 3)]
    assert all(o.result.success for o in outcomes), [o.result.explanation for o in outcomes]
    again = bimanual.run(1)
    assert again.steps == outcomes[0].steps and np.array_equal(again.result.flags, outcomes[0].result.flags)


@pytest.mark.parametrize(("mode", "seed"), [("unimanual-right", 3), ("unimanual-left", 7)])
def test_robot_operator_pushes_taps_and_moves_to_the_lower_level(scenes, demonstrate, mode: str, seed: int) -> None:  # type: ignore[no-untyped-def]
    demonstration = demonstrate(*scenes("shoe_rack", "locoman", mode), seed)
    result, operator, torso = demonstration.result, demonstration.operator, demonstration.commands[:, :6]
    assert result.success and result.score == 5, result.explanation
    assert isinstance(operator.rig, LeaningRig) and not operator.jobs
    inward = 1.0 if mode == "unimanual-right" else -1.0
    assert torso[:, 0].max() > 0.02 and (inward * torso[:, 5]).max() > 0.05  # leans in and turns inward
    flags = result.flags.astype(int)
    assert np.all(np.diff(flags, axis=0) >= 0) and flags[:, 0].argmax() < flags[:, 2].argmax() < flags[:, 3].argmax()


def test_robot_bimanual_operator_taps_the_shoe_into_line_with_its_pair(scenes, demonstrate) -> None:  # type: ignore[no-untyped-def]
    demonstration = demonstrate(*scenes("shoe_rack", "locoman", "bimanual"), 2)
    result, operator, torso = demonstration.result, demonstration.operator, demonstration.commands[:, :6]
    assert result.success and result.score == 3, result.explanation
    assert not operator.jobs and np.allclose(torso, torso[0])  # kneeling, the torso holds its reset pose
