"""The scripted shoe-rack demonstrator: taps shoes into line through the human's teleoperation path."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman.errors import ConfigError
from human2locoman.sim.env import EnvConfig, H2LEnv
from human2locoman.tasks.collect import CollectConfig, Demonstrator
from human2locoman.tasks.operators.shoe_rack import shoe_rack_operator
from human2locoman.tasks.registry import make_task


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


def test_operator_refuses_the_robot() -> None:
    task = make_task("shoe_rack", "locoman", "bimanual")
    env = H2LEnv(EnvConfig.quick("locoman", "bimanual", objects=task.objects()), render_mode=None)
    plan = task.sample_episode(0)
    env.reset(seed=0, options={"object_poses": plan.object_poses})
    with pytest.raises(ConfigError, match="human"):
        shoe_rack_operator(task, plan, env)  # type: ignore[arg-type]
    env.close()
