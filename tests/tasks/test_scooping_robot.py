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
from human2locoman.sim.env import EnvConfig, H2LEnv
from human2locoman.tasks.base import TaskResult
from human2locoman.tasks.collect import CollectConfig, collect
from human2locoman.tasks.operators import make_operator
from human2locoman.tasks.operators.motion import HandPath
from human2locoman.tasks.operators.scooping_robot import GripperToolRig
from human2locoman.tasks.registry import make_task
from human2locoman.tasks.scooping import Scooping
from human2locoman.teleop.mapping import RobotMapper
from human2locoman.teleop.robots import EnvRobot
from human2locoman.teleop.xr import UnifiedFrame


@pytest.fixture(scope="module")
def scene():  # type: ignore[no-untyped-def]
    """LocoMan scooping tasks and image-less envs by mode, closed after the module."""
    made: dict[str, tuple[Scooping, H2LEnv]] = {}

    def get(mode: str) -> tuple[Scooping, H2LEnv]:
        if mode not in made:
            task = make_task("scooping", "locoman", mode)
            assert isinstance(task, Scooping)
            made[mode] = task, H2LEnv(EnvConfig.quick("locoman", mode, objects=task.objects()), render_mode=None)
        return made[mode]

    yield get
    for _, env in made.values():
        env.close()


def test_rig_turns_the_gripper_about_its_grasp_point(scene) -> None:  # type: ignore[no-untyped-def]
    task, env = scene("unimanual-right")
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


def demonstrate(task: Scooping, env: H2LEnv, seed: int) -> TaskResult:
    """One LocoMan demonstration as ``h2l collect scripted`` runs it (XR frame -> unified frame -> eq. 1 ->
    EnvRobot), without images."""
    plan = task.sample_episode(seed)
    robot = EnvRobot(env, plan.object_poses)
    robot.reset(seed)
    operator = make_operator(task, plan, env)
    assert isinstance(operator.rig, GripperToolRig)
    mapper = RobotMapper(task.mode)  # type: ignore[arg-type]
    first = operator.frame(0.0)
    unified = UnifiedFrame.from_head(first.head)
    mapper.reset(robot.default_command(), unified.apply(first))
    monitor = task.monitor()
    for k in range(int(np.ceil(operator.duration_s * env.config.fps))):
        robot.step(mapper(unified.apply(operator.frame(k / env.config.fps))), images=False)
        monitor.update(*task.conditions(env, plan))
    return monitor.result()


@pytest.mark.parametrize(("mode", "seed"), [("unimanual-right", 1), ("unimanual-left", 2)])
def test_robot_operator_grasps_scoops_dumps_and_puts_the_shovel_back(scene, mode: str, seed: int) -> None:  # type: ignore[no-untyped-def]
    task, env = scene(mode)
    result = demonstrate(task, env, seed)
    assert result.success and result.score == len(task.substeps) + 1, result.explanation
    flags = result.flags.astype(int)
    assert np.all(np.diff(flags, axis=0) >= 0) and np.all(np.diff(flags.argmax(axis=0)) > 0)  # one after the other
    assert np.array_equal(demonstrate(task, env, seed).flags, result.flags)  # the same seed, the same episode


def test_collect_writes_a_robot_episode_that_passes_the_data_check(tmp_path: Path) -> None:
    config = CollectConfig(task="scooping", body="locoman", episodes=1, out=tmp_path, progress=False)
    entries = collect(config)
    assert [e["success"] for e in entries][-1] and sum(e["success"] for e in entries) == 1
    files = sorted(tmp_path.glob("*.hdf5"))
    assert len(files) == 1 and check_episode(files[0]) == []
