"""Scripted, physically simulated transitions between operation modes."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from human2locoman import geometry
from human2locoman.control.modes import MODES, mode_spec, transition_keyframes
from human2locoman.errors import ConfigError
from human2locoman.sim.robot import SCENE_XML, LocoManRobot


def _run_transition(robot: LocoManRobot, mode: str) -> tuple[float, float]:
    """Run until the transition ends; returns the lowest trunk height and the largest roll seen."""
    robot.transition(mode)
    assert robot.in_transition
    lowest, worst_roll = np.inf, 0.0
    while robot.in_transition:
        robot.step()
        trunk = robot.data.xpos[robot.layout.trunk_body]
        roll = geometry.matrix_to_rpy(robot.data.xmat[robot.layout.trunk_body].reshape(3, 3))[0]
        lowest, worst_roll = min(lowest, float(trunk[2])), max(worst_roll, abs(float(roll)))
    return lowest, worst_roll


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


def test_stance_to_bimanual_sits_down_without_falling() -> None:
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
    seats = data.site_xpos[robot.layout.seat_sites]
    assert np.all(seats[:, 2] < 0.01)


def test_every_mode_pair_has_a_plan_or_a_clear_refusal() -> None:
    for start in MODES:
        for goal in MODES:
            if start == "bimanual" and goal != "bimanual":
                with pytest.raises(ConfigError, match="bimanual"):
                    transition_keyframes(start, goal, 1.0)
            else:
                frames = transition_keyframes(start, goal, 1.0)
                assert (len(frames) == 0) == (start == goal)
    with pytest.raises(ConfigError, match="mode must be one of"):
        transition_keyframes("stance", "flying", 1.0)
