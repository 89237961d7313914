"""Scooping: placements for many seeds, the on-shovel test and the success detector on teleported states."""

from __future__ import annotations

import itertools
import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman.errors import ConfigError
from human2locoman.tasks import scooping
from human2locoman.tasks.base import FALLEN_M, grasp_point
from human2locoman.tasks.registry import load_config, make_task
from human2locoman.tasks.scooping import Scooping, blade
from human2locoman.tasks.shoe_rack import footprint_extents

CASES = list(itertools.product(("human", "locoman"), ("unimanual-right", "unimanual-left")))


def apart(center: np.ndarray, extents: np.ndarray, basket) -> bool:  # type: ignore[no-untyped-def]
    """Whether a footprint (axis-aligned box) clears a basket's outer walls."""
    outer = np.asarray(basket.half) + basket.wall
    return bool(np.any(np.abs(center - np.asarray(basket.center)) >= extents + outer))


@pytest.mark.parametrize(("body", "mode"), CASES)
def test_every_seed_rests_the_shovel_in_its_area_and_the_clump_in_the_litter_box(body: str, mode: str) -> None:
    task = make_task("scooping", body, mode)
    assert isinstance(task, Scooping)
    for seed in range(200):
        plan = task.sample_episode(seed)
        shovel, clump = plan.targets["shovel"], plan.targets["litter"]
        pose, extents = plan.object_poses[shovel.name], footprint_extents(shovel, plan.object_poses[shovel.name][5])
        assert np.all(np.abs(pose[:2] - task.shovel_area.center) <= np.asarray(task.shovel_area.half) - extents + 1e-9)
        assert pose[2] == pytest.approx(task.shovel_area.z + shovel.half_height)
        assert apart(pose[:2], extents, task.litter_box) and apart(pose[:2], extents, task.bin)
        litter = plan.object_poses[clump.name]
        assert task.litter_box.contains(litter[:3]) and not task.bin.contains(litter[:3])
        assert np.all(
            np.abs(litter[:2] - task.litter_box.center) <= np.asarray(task.litter_box.half) - clump.radius + 1e-9
        )
        again = task.sample_episode(seed)
        assert all(np.array_equal(again.object_poses[k], v) for k, v in plan.object_poses.items())
    if mode == "unimanual-left":
        right = make_task("scooping", body, "unimanual-right")
        assert task.bin.center == (right.bin.center[0], -right.bin.center[1])  # type: ignore[attr-defined]


def test_object_sets_and_config_errors(set_names) -> None:  # type: ignore[no-untyped-def]
    robot, human, ood = set_names("scooping", "unimanual-right")
    assert robot < human and not ood & human
    with pytest.raises(ConfigError, match="unimanual"):
        make_task("scooping", "human", "bimanual")
    config = load_config("scooping")
    with pytest.raises(ConfigError, match="flat_tilt"):
        Scooping({**config, "flat_tilt": 0.9}, "human", "unimanual-right", "robot")
    with pytest.raises(ConfigError, match="spoon"):
        Scooping(
            {**config, "sets": {"robot": {"shovels": ["spoon"], "litter": ["grey_clump"]}}},
            "human",
            "unimanual-right",
            "robot",
        )


@pytest.mark.parametrize(("body", "mode"), [("human", "unimanual-right"), ("locoman", "unimanual-left")])
def test_detector_scores_a_teleported_scoop_and_not_a_miss(scenes, teleport, body: str, mode: str) -> None:  # type: ignore[no-untyped-def]
    task, env = scenes("scooping", body, mode)
    assert isinstance(task, Scooping)
    plan = task.sample_episode(4)
    shovel, clump = plan.targets["shovel"], plan.targets["litter"]
    env.reset(seed=0, options={"object_poses": plan.object_poses})
    idle = env.default_command()
    monitor = task.monitor()
    for _ in range(15):
        env.step(idle)
        monitor.update(*task.conditions(env, plan))
    assert monitor.result().score == 0 and "grasp" in monitor.result().explanation

    over_bin = np.array([*task.bin.center, task.bin.z + task.bin.height + 0.08])
    in_bin = np.array([*task.bin.center, task.bin.z + clump.half_height])
    beside_bin = in_bin + np.array([task.bin.half[0] + 0.05, 0.0, 0.0])

    def scoop_and_tilt(monitor, tilt_at: np.ndarray) -> None:  # type: ignore[no-untyped-def]
        held = grasp_point(env, task.hand) + np.array([0.0, 0.0, 0.04])
        teleport(env, shovel.name, held)
        monitor.update(*task.conditions(env, plan))
        on_blade = task.blade_pose(env, shovel)[:3, 3] + np.array([0.0, 0.0, blade(shovel).size[2] + clump.half_height])
        teleport(env, clump.name, on_blade)
        assert task.on_shovel(env, shovel, clump)
        monitor.update(*task.conditions(env, plan))
        teleport(env, shovel.name, tilt_at, (0.9, 0.0, 0.0))
        monitor.update(*task.conditions(env, plan))

    missed = task.monitor()
    scoop_and_tilt(missed, over_bin)
    teleport(env, clump.name, beside_bin)
    missed.update(*task.conditions(env, plan))
    assert missed.result().done.tolist() == [True, True, True, False, False] and missed.result().score == 3

    solved = task.monitor()
    scoop_and_tilt(solved, over_bin)
    teleport(env, clump.name, in_bin)
    solved.update(*task.conditions(env, plan))
    teleport(env, shovel.name, plan.object_poses[shovel.name][:3], (0.0, 0.0, plan.object_poses[shovel.name][5]))
    for _ in range(15):
        env.step(idle)
        solved.update(*task.conditions(env, plan))
    assert solved.result().success and solved.result().score == 6

    not_over = task.monitor()
    scoop_and_tilt(not_over, plan.object_poses[shovel.name][:3] + np.array([0.0, 0.0, 0.1]))
    assert not_over.result().score == 2 and "tilt" in not_over.result().explanation


@pytest.mark.parametrize("body", ["human", "locoman"])
def test_the_shovel_or_the_clump_off_its_stand_loses_the_episode(scenes, teleport, monkeypatch, body: str) -> None:  # type: ignore[no-untyped-def]
    task, env = scenes("scooping", body, "unimanual-right")
    assert isinstance(task, Scooping)
    plan = task.sample_episode(6)
    env.reset(seed=6, options={"object_poses": plan.object_poses})
    assert task.lost(env, plan) is None, "at rest: the shovel on its stand, the clump in the litter box"
    shovel, clump = plan.targets["shovel"], plan.targets["litter"]
    on_the_floor = np.array([0.3, 0.9, 0.02])
    rest = np.asarray(plan.object_poses[clump.name][:3])
    teleport(env, clump.name, rest - np.array([0.0, 0.0, FALLEN_M / 2]))
    assert task.lost(env, plan) is None, "less than FALLEN_M below where it rested"
    teleport(env, clump.name, on_the_floor)
    reason = task.lost(env, plan)
    assert reason is not None and clump.name in reason and "outside the bin" in reason
    teleport(env, clump.name, np.array([*task.bin.center, task.bin.z + clump.half_height]))
    assert task.lost(env, plan) is None, "in the bin, wherever the bin stands"
    teleport(env, shovel.name, on_the_floor)
    reason = task.lost(env, plan)
    assert reason is not None and shovel.name in reason and "off its stand" in reason
    monkeypatch.setattr(scooping, "grasp_point", lambda env, hand: on_the_floor)
    assert task.lost(env, plan) is None, "low, but in its hand"
    on_blade = task.blade_pose(env, shovel)[:3, 3] + np.array([0.0, 0.0, blade(shovel).size[2] + clump.half_height])
    teleport(env, clump.name, on_blade)
    assert task.on_shovel(env, shovel, clump) and task.lost(env, plan) is None, "low, but on the held shovel"
