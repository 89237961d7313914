"""Scripted, physically simulated transitions between operation modes."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from human2locoman import geometry
from human2locoman.control.modes import MODES, STANCE_HEIGHT, mode_spec, transition_keyframes
from human2locoman.errors import ConfigError
from human2locoman.sim.robot import SCENE_XML, LocoManRobot

MAX_TRUNK_SPEED = 0.7
MAX_TRUNK_ANGULAR_SPEED = 2.5
"""Smoothness bounds of every transition's trunk motion (m/s, rad/s)."""


def _run_transition(robot: LocoManRobot, mode: str) -> tuple[float, float]:
    """Run until the transition ends; returns the lowest trunk height and the largest roll seen, and checks
    that the trunk never moves faster than the smoothness bounds."""
    robot.transition(mode)
    assert robot.in_transition
    lowest, worst_roll = np.inf, 0.0
    base = robot.layout.base_dof
    while robot.in_transition:
        robot.step()
        trunk = robot.data.xpos[robot.layout.trunk_body]
        roll = geometry.matrix_to_rpy(robot.data.xmat[robot.layout.trunk_body].reshape(3, 3))[0]
        lowest, worst_roll = min(lowest, float(trunk[2])), max(worst_roll, abs(float(roll)))
        velocity = robot.data.qvel[base : base + 6]
        assert np.linalg.norm(velocity[:3]) < MAX_TRUNK_SPEED
        assert np.linalg.norm(velocity[3:]) < MAX_TRUNK_ANGULAR_SPEED
    return lowest, worst_roll


def _assert_standing(robot: LocoManRobot) -> None:
    """Settled in stance: four feet on the ground, trunk level at stance height, tracking its target."""
    for _ in range(400):
        robot.step()
    data, lay = robot.data, robot.layout
    assert robot.mode == "stance"
    assert np.all(data.site_xpos[lay.foot_sites][:, 2] < 0.025)
    assert data.xpos[lay.trunk_body][2] == pytest.approx(STANCE_HEIGHT, abs=0.01)
    roll, pitch, _ = geometry.matrix_to_rpy(data.xmat[lay.trunk_body].reshape(3, 3))
    assert abs(roll) < math.radians(1.0) and abs(pitch) < math.radians(1.0)
    state = robot.state()
    assert state.body_error[0] < 0.005
    assert state.body_error[1] < math.radians(1.0)


@pytest.mark.parametrize("arm", ["right", "left"])
def test_stance_to_unimanual_and_back(arm: str) -> None:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    robot = LocoManRobot(model, data)
    robot.reset("stance")
    lowest, roll = _run_transition(robot, f"unimanual-{arm}")
    assert robot.mode == f"unimanual-{arm}"
    assert lowest > 0.25
    assert roll < math.radians(3.0)
    foot = robot.layout.foot_sites[0 if arm == "right" else 1]
    assert data.site_xpos[foot][2] > 0.04
    for _ in range(400):
        robot.step()
    state = robot.state()
    assert state.body_error[0] < 0.005
    assert state.body_error[1] < math.radians(1.0)
    active = 0 if arm == "right" else 1
    assert state.eef_error[active, 0] < 0.01
    command = robot.default_command()
    command[4] += 0.1
    robot.set_target(command)
    assert robot.last_report.ok, str(robot.last_report)
    for _ in range(600):
        robot.step()
    assert robot.state().body[4] == pytest.approx(command[4], abs=math.radians(1.0))
    lowest, roll = _run_transition(robot, "stance")
    assert robot.mode == "stance"
    assert lowest > 0.25
    assert roll < math.radians(3.0)
    assert data.site_xpos[foot][2] < 0.025


def test_stance_to_bimanual_kneels_down_without_falling() -> None:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    robot = LocoManRobot(model, data)
    robot.reset("stance")
    _, roll = _run_transition(robot, "bimanual")
    assert robot.mode == "bimanual"
    assert roll < math.radians(3.0)
    for _ in range(400):
        robot.step()
    state = robot.state()
    pitch = geometry.matrix_to_rpy(data.xmat[robot.layout.trunk_body].reshape(3, 3))[1]
    assert pitch == pytest.approx(mode_spec("bimanual").torso_rpy[1], abs=math.radians(2.0))
    assert state.body_error[1] < math.radians(1.0)
    assert np.all(state.eef_error[:, 0] < 0.01)
    knees = data.site_xpos[robot.layout.knee_sites[2:]]
    assert np.all(knees[:, 2] < 0.03), "kneeling on the hind shins"


def _kneeling_robot(knelt_down: bool) -> LocoManRobot:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    robot = LocoManRobot(model, mujoco.MjData(model))
    if not knelt_down:
        robot.reset("bimanual")
        return robot
    robot.reset("stance")
    _run_transition(robot, "bimanual")
    for _ in range(200):
        robot.step()
    return robot


@pytest.mark.parametrize("knelt_down", [False, True], ids=["reset-to-bimanual", "after-kneeling-down"])
def test_bimanual_stands_up_to_stance(knelt_down: bool) -> None:
    robot = _kneeling_robot(knelt_down)
    _, roll = _run_transition(robot, "stance")
    assert roll < math.radians(3.0)
    _assert_standing(robot)


def test_every_mode_pair_has_a_plan() -> None:
    for start in MODES:
        for goal in MODES:
            frames = transition_keyframes(start, goal, 1.0)
            assert (len(frames) == 0) == (start == goal)
            assert all(frame.duration > 0.0 for frame in frames)
    with pytest.raises(ConfigError, match="mode must be one of"):
        transition_keyframes("stance", "flying", 1.0)
