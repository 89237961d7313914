"""LocoMan's scripted scooping demonstrator (work in progress): the gripper-turning rig and the grasp and scoop
through eq. 1, the safety filter and the whole-body controller."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman import geometry
from human2locoman.sim.env import EnvConfig, H2LEnv
from human2locoman.tasks.operators.motion import HandPath
from human2locoman.tasks.operators.scooping_robot import GripperToolRig, scooping_robot_operator
from human2locoman.tasks.registry import make_task
from human2locoman.tasks.scooping import Scooping
from human2locoman.teleop.mapping import RobotMapper
from human2locoman.teleop.robots import EnvRobot
from human2locoman.teleop.xr import UnifiedFrame


@pytest.fixture(scope="module")
def scene():  # type: ignore[no-untyped-def]
    task = make_task("scooping", "locoman", "unimanual-right")
    assert isinstance(task, Scooping)
    env = H2LEnv(EnvConfig.quick("locoman", "unimanual-right", objects=task.objects()), render_mode=None)
    yield task, env
    env.close()


def test_rig_turns_the_gripper_about_its_grasp_point(scene) -> None:  # type: ignore[no-untyped-def]
    task, env = scene
    plan = task.sample_episode(0)
    EnvRobot(env, plan.object_poses).reset(0)
    turns = HandPath().add(0.0, np.zeros(3), False).add(1.0, np.array([0.4, 0.3, 0.2]), False)
    rig = GripperToolRig(env, 0.03, "right", turns)
    point = rig.rest("right") + np.array([0.05, 0.0, -0.01])
    p0 = env.default_command()
    reset = geometry.make_pose(np.eye(3), rig.idle("right")[:3, 3])
    assert np.allclose(rig.wrist("right", rig.rest("right"), 0.0)[:3, 3], reset[:3, 3])
    assert np.allclose(rig.turn(0.0), geometry.axis_angle_to_matrix(rig.level_pitch * rig.across))
    wrist = rig.wrist("right", point, 1.0)
    eef = geometry.rpy_to_matrix(p0[9:12]) @ wrist[:3, :3]  # eq. 1 with an unrotated reset wrist
    assert np.allclose(eef, rig.turn(1.0) @ rig.eef0)
    assert np.allclose(wrist[:3, 3] - reset[:3, 3], point - rig.rest("right"))  # the grasp point does not move
    pointing = -(rig.turn(1.0) @ rig.eef0)[:, 2]
    assert np.arctan2(-pointing[2], np.linalg.norm(pointing[:2])) == pytest.approx(0.2, abs=0.05)  # tip down


def test_robot_operator_grasps_the_shovel_and_scoops_the_clump(scene) -> None:  # type: ignore[no-untyped-def]
    task, env = scene
    plan = task.sample_episode(1)
    robot = EnvRobot(env, plan.object_poses)
    robot.reset(1)
    operator = scooping_robot_operator(task, plan, env)
    mapper = RobotMapper("unimanual-right")
    first = operator.frame(0.0)
    unified = UnifiedFrame.from_head(first.head)
    mapper.reset(robot.default_command(), unified.apply(first))
    monitor = task.monitor()
    for k in range(int(np.ceil(operator.duration_s * env.config.fps))):
        robot.step(mapper(unified.apply(operator.frame(k / env.config.fps))), images=False)
        monitor.update(*task.conditions(env, plan))
    result = monitor.result()
    assert result.done[:2].all(), result.explanation  # grasp and scoop (tilt over the bin: not yet)
