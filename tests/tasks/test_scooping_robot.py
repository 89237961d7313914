"""LocoMan's scripted scooping demonstrator: the rig that turns the gripper about its grasp point, whole
demonstrations through eq. 1, the safety filter and the whole-body controller, and a collected episode."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman import geometry
from human2locoman.data.validate import check_episode
from human2locoman.tasks.collect import CollectConfig, collect
from human2locoman.tasks.operators.motion import HandPath
from human2locoman.tasks.operators.scooping_robot import GripperToolRig
from human2locoman.teleop.robots import EnvRobot


def test_rig_turns_the_gripper_about_its_grasp_point(scenes) -> None:  # type: ignore[no-untyped-def]
    task, env = scenes("scooping", "locoman", "unimanual-right")
    plan = task.sample_episode(0)
    EnvRobot(env, plan.object_poses).reset(0)
    turns = HandPath().add(0.0, np.zeros(3), False).add(1.0, np.array([0.4, 0.3, 0.2]), False)
    rig = GripperToolRig(env, 0.03, "right", turns)
    point = rig.rest("right") + np.array([0.05, 0.0, -0.01])
    p0 = env.default_command()
    reset = geometry.make_pose(np.eye(3), rig.idle("right")[:3, 3])
    assert np.allclose(rig.wrist("right", rig.rest("right"), 0.0)[:3, 3], reset[:3, 3])
    assert np.allclose(rig.gripper_turn(0.0), geometry.axis_angle_to_matrix(rig.level_pitch * rig.across))
    wrist = rig.wrist("right", point, 1.0)
    eef = geometry.rpy_to_matrix(p0[9:12]) @ wrist[:3, :3]  # eq. 1 with an unrotated reset wrist
    assert np.allclose(eef, rig.gripper_turn(1.0) @ rig.eef0)
    assert np.allclose(wrist[:3, 3] - reset[:3, 3], point - rig.rest("right"))  # the grasp point does not move
    pointing = -(rig.gripper_turn(1.0) @ rig.eef0)[:, 2]
    assert np.arctan2(-pointing[2], np.linalg.norm(pointing[:2])) == pytest.approx(0.2, abs=0.05)  # tip down


SEEDS = {"unimanual-right": range(1, 5), "unimanual-left": range(2, 6)}
AT_LEAST = 3
"""LocoMan's demonstrations must do every substep in order on at least 3 of each mode's 4 seeds. Measured with this
loop on AMD (EPYC): right 20/20, left 20/20 (seeds 0-19); on Intel (benchmarks/RESULTS.md): 60/60, 40/40."""


@pytest.mark.parametrize("mode", ["unimanual-right", "unimanual-left"])
def test_robot_operator_grasps_scoops_dumps_and_puts_the_shovel_back(scenes, demonstrate_fully, mode: str) -> None:  # type: ignore[no-untyped-def]
    task, env = scenes("scooping", "locoman", mode)
    for demonstration in demonstrate_fully(task, env, SEEDS[mode], AT_LEAST):
        assert isinstance(demonstration.operator.rig, GripperToolRig)


def test_collect_writes_a_robot_episode_that_passes_the_data_check(tmp_path: Path) -> None:
    config = CollectConfig(task="scooping", body="locoman", episodes=1, out=tmp_path, progress=False)
    entries = collect(config)
    assert [e["success"] for e in entries][-1] and sum(e["success"] for e in entries) == 1
    files = sorted(tmp_path.glob("*.hdf5"))
    assert len(files) == 1 and check_episode(files[0]) == []
