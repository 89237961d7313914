"""Toy collection knows when an episode is lost: a toy on the floor, outside the basket and out of its hand."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import Scenes, Teleport

from human2locoman.tasks import toy_collection
from human2locoman.tasks.toy_collection import FALLEN_M, ToyCollection

CASES = [("locoman", "unimanual-right"), ("locoman", "bimanual"), ("human", "unimanual-right"), ("human", "bimanual")]


@pytest.mark.parametrize(("body", "mode"), CASES)
def test_a_toy_on_the_floor_outside_the_basket_loses_the_episode(
    scenes: Scenes, teleport: Teleport, monkeypatch: pytest.MonkeyPatch, body: str, mode: str
) -> None:
    task, env = scenes("toy_collection", body, mode)
    assert isinstance(task, ToyCollection)
    plan = task.sample_episode(3)
    env.reset(seed=3, options={"object_poses": plan.object_poses})
    assert task.lost(env, plan) is None, "at rest on its support"
    toy = next(iter(plan.targets.values()))
    rest = np.asarray(plan.object_poses[toy.name][:3])
    basket = task.layout.basket
    over_basket = np.array([*basket.center, basket.z + 0.01])
    teleport(env, toy.name, over_basket)
    assert task.lost(env, plan) is None, "in the basket, however far below its support"
    teleport(env, toy.name, rest - np.array([0.0, 0.0, FALLEN_M / 2]))
    assert task.lost(env, plan) is None, "less than FALLEN_M below its support"
    floor = np.array([rest[0], rest[1] + (-0.25 if rest[1] < basket.center[1] else 0.25), 0.03])
    assert not basket.over(floor)
    teleport(env, toy.name, floor)
    reason = task.lost(env, plan)
    assert reason is not None and toy.name in reason and "outside the basket" in reason
    monkeypatch.setattr(toy_collection, "grasp_point", lambda env, hand: floor + 0.01)
    assert task.lost(env, plan) is None, "low, but in its hand"
