"""Each safety check rejects a target built to violate it, accepts a safe one, and says why."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from human2locoman.control.safety import SafetyReport
from human2locoman.sim.robot import SCENE_XML, LocoManRobot


@pytest.fixture(scope="module")
def robot() -> LocoManRobot:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    robot = LocoManRobot(model, mujoco.MjData(model))
    robot.reset("unimanual-right")
    return robot


def _check_command(robot: LocoManRobot, changes: dict[int, float]) -> SafetyReport:
    command = robot.default_command()
    for index, delta in changes.items():
        command[index] += delta
    return robot.safety.check(robot._command_to_targets(command), robot.data.qpos)


def test_nominal_and_moderate_targets_are_safe(robot: LocoManRobot) -> None:
    assert _check_command(robot, {}).ok
    report = _check_command(robot, {3: 0.2, 4: -0.1, 5: 0.15, 7: 0.05})
    assert report.ok, str(report)
    assert str(report) == "safe"


def test_joint_limit_violation_is_rejected(robot: LocoManRobot) -> None:
    report = _check_command(robot, {6: 0.12})
    assert report.failed == ["joint_limit"]
    assert report.values["joint_limit"] > 0.0


def test_singular_leg_is_rejected(robot: LocoManRobot) -> None:
    report = _check_command(robot, {4: 0.25})
    assert report.failed == ["singular_right"]
    assert report.values["singular_right"] <= robot.config.safety.manipulability_threshold


def test_knee_too_close_to_ground_is_rejected(robot: LocoManRobot) -> None:
    report = _check_command(robot, {2: -0.075})
    assert report.failed == ["ground_knee"]
    assert report.values["ground_knee"] < robot.config.safety.knee_clearance


def test_gripper_and_foot_below_clearance_are_rejected(robot: LocoManRobot) -> None:
    report = _check_command(robot, {8: -0.13})
    assert "ground_gripper_right" in report.failed
    assert "ground_foot" in report.failed
    assert report.values["ground_gripper_right"] < robot.config.safety.gripper_clearance
    assert "ground_gripper_right=" in str(report)


def test_self_collision_is_rejected(robot: LocoManRobot) -> None:
    targets = robot._command_to_targets(robot.default_command())
    left_knee = robot.data.site_xpos[robot.layout.knee_sites[1]]
    targets.eef_pos[0] = left_knee + np.array([0.08, -0.02, 0.0])
    report = robot.safety.check(targets, robot.data.qpos)
    assert "self_collision" in report.failed
    assert report.values["self_collision"] >= 1


def test_rejected_command_keeps_tracking_the_previous_one() -> None:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    robot = LocoManRobot(model, mujoco.MjData(model))
    robot.reset("unimanual-right")
    safe = robot.default_command()
    safe[4] = 0.1
    robot.set_target(safe)
    assert robot.last_report.ok
    unsafe = safe.copy()
    unsafe[8] -= 0.13
    robot.set_target(unsafe)
    assert not robot.last_report.ok
    for _ in range(400):
        robot.step()
    state = robot.state()
    assert state.body[4] == pytest.approx(0.1, abs=0.01)
    assert state.eef[2] == pytest.approx(safe[8], abs=0.01)


def test_accepted_command_is_the_last_safe_goal_as_clipped() -> None:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    robot = LocoManRobot(model, mujoco.MjData(model))
    robot.reset("unimanual-right")
    np.testing.assert_array_equal(robot.accepted_command(), robot.default_command())
    safe = robot.default_command()
    safe[4], safe[18] = 0.1, 5.0
    robot.set_target(safe)
    accepted = robot.accepted_command()
    assert robot.last_report.ok
    np.testing.assert_array_equal(accepted[:18], safe[:18])
    assert accepted[18] == pytest.approx(robot.layout.gripper_range[0, 1])
    unsafe = safe.copy()
    unsafe[8] -= 0.13
    robot.set_target(unsafe)
    assert not robot.last_report.ok
    np.testing.assert_array_equal(robot.accepted_command(), accepted)
    robot.transition("stance")
    robot.step()
    robot.set_target(robot.default_command())
    np.testing.assert_array_equal(robot.accepted_command(), accepted)
