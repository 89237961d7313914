"""The whole-body controller tracks step and ramp targets and reports its tracking error."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from human2locoman import geometry
from human2locoman.sim.robot import SCENE_XML, LocoManRobot

STEPS_PER_FRAME = 13


def _robot(mode: str) -> LocoManRobot:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    robot = LocoManRobot(model, mujoco.MjData(model))
    robot.reset(mode)
    return robot


def _run(robot: LocoManRobot, seconds: float) -> None:
    for _ in range(round(seconds / robot.model.opt.timestep)):
        robot.step()


@pytest.mark.parametrize(("mode", "index", "delta"), [("unimanual-right", 4, 0.15), ("unimanual-left", 3, -0.3),
                                                      ("stance", 2, -0.04), ("stance", 5, 0.2)])  # fmt: skip
def test_torso_step_target_is_reached(mode: str, index: int, delta: float) -> None:
    robot = _robot(mode)
    command = robot.default_command()
    command[index] += delta
    robot.set_target(command)
    assert robot.last_report.ok, str(robot.last_report)
    _run(robot, 1.5)
    state = robot.state()
    assert np.abs(state.body[:3] - command[:3]).max() < 0.004
    assert np.abs(geometry.wrap_angle(state.body[3:] - command[3:6])).max() < math.radians(1.0)
    assert state.body_error[0] < 0.004
    assert state.body_error[1] < math.radians(1.0)


def test_torso_yaw_ramp_is_followed_closely() -> None:
    robot = _robot("unimanual-right")
    command = robot.default_command()
    worst = 0.0
    for frame in range(60):
        command[5] = 0.3 * frame / 60
        robot.set_target(command)
        for _ in range(STEPS_PER_FRAME):
            robot.step()
        state = robot.state()
        worst = max(worst, float(state.body_error[1]))
        lag = abs(state.body[5] - command[5])
        assert lag < math.radians(3.0)
    assert worst < math.radians(1.5)


def test_end_effector_step_and_reported_error() -> None:
    robot = _robot("unimanual-right")
    command = robot.default_command()
    command[6:9] += (0.03, 0.03, 0.04)
    robot.set_target(command)
    assert robot.last_report.ok, str(robot.last_report)
    robot.step()
    moving = robot.state()
    _run(robot, 1.5)
    state = robot.state()
    assert np.linalg.norm(state.eef[:3] - command[6:9]) < 0.005
    assert state.eef_error[0, 0] < 0.005
    assert state.eef_error[0, 1] < math.radians(2.0)
    assert state.eef_error[1].tolist() == [0.0, 0.0]
    assert moving.eef_error[0, 0] < state.eef_error[0, 0] + 0.05


def test_gripper_opens_and_closes_on_command() -> None:
    robot = _robot("unimanual-left")
    command = robot.default_command()
    command[19] = 1.2
    robot.set_target(command)
    _run(robot, 0.6)
    assert robot.state().gripper[1] == pytest.approx(1.2, abs=0.03)
    assert robot.state().gripper_error[1] < 0.03
    command[19] = 0.01
    robot.set_target(command)
    _run(robot, 0.6)
    assert robot.state().gripper[1] < 0.05


def test_bimanual_arms_track_both_grippers() -> None:
    robot = _robot("bimanual")
    command = robot.default_command()
    command[8] += 0.03
    command[14] += 0.03
    command[6 + 5] += 0.3
    robot.set_target(command)
    assert robot.last_report.ok, str(robot.last_report)
    _run(robot, 1.5)
    state = robot.state()
    assert np.linalg.norm(state.eef[:3] - command[6:9]) < 0.005
    assert np.linalg.norm(state.eef[6:9] - command[12:15]) < 0.005
    assert state.body_error[0] < 0.005
