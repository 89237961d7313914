"""LocoMan's scripted pouring demonstrator: the rolling rig turns the gripper about a world axis through eq. 1, and
a whole demonstration (picked up, poured, put down) is recorded as an episode that passes the checker."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman import geometry
from human2locoman.data.validate import check_episode
from human2locoman.tasks import operators
from human2locoman.tasks.collect import CollectConfig, Demonstrator
from human2locoman.tasks.operators.pouring import TiltPath
from human2locoman.tasks.operators.pouring_robot import RollingRig, robot_pouring_operator
from human2locoman.teleop.mapping import scaled_relative_rotation


@pytest.fixture(scope="module")
def robot(tmp_path_factory: pytest.TempPathFactory) -> Demonstrator:
    config = CollectConfig(task="pouring", body="locoman", mode="bimanual", progress=False)
    demonstrator = Demonstrator(config, stage_dir=tmp_path_factory.mktemp("stage"))
    yield demonstrator
    demonstrator.close()


def test_the_rolling_rig_turns_the_gripper_about_a_world_axis_and_keeps_its_grasp_point(robot: Demonstrator) -> None:
    env = robot.env
    env.reset(seed=0)
    rig = RollingRig(env)
    axis = np.array([1.0, 0.0, 0.0])
    rig.tilts = {"left": TiltPath(axis).add(0.0, 0.0).add(1.0, 1.7)}
    reset_gripper = geometry.rpy_to_matrix(env.default_command()[15:18])
    grasp = rig.rest("left") + np.array([0.0, -0.1, 0.02])
    upright, rolled = RollingRig(env).wrist("left", grasp, 1.0), rig.wrist("left", grasp, 1.0)
    np.testing.assert_allclose(rolled[:3, 3], upright[:3, 3], atol=1e-12)
    gripper = reset_gripper @ scaled_relative_rotation(rig.idle("left")[:3, :3], rolled[:3, :3], 1.0)
    np.testing.assert_allclose(gripper, geometry.rot_x(1.7) @ reset_gripper, atol=1e-9)


def test_robot_demonstration_pours_the_ball_and_records_a_valid_episode(
    robot: Demonstrator, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(operators, "make_operator", robot_pouring_operator)
    outcome = robot.run(0)
    assert outcome.result.success, outcome.result.explanation
    firsts = [int(np.argmax(outcome.result.flags[:, i])) for i in range(3)]
    assert firsts[0] < firsts[1] < firsts[2], "picked up, then poured, then put down"
    assert outcome.path is not None and check_episode(outcome.path) == []
