"""The robot stands still for 20 simulated seconds in every mode, and a seed fixes the whole rollout."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from human2locoman.control.modes import MODES
from human2locoman.sim.robot import SCENE_XML, LocoManRobot


def _robot() -> LocoManRobot:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    return LocoManRobot(model, mujoco.MjData(model))


@pytest.mark.parametrize("mode", MODES)
def test_stands_twenty_seconds_without_falling_or_drifting(mode: str) -> None:
    robot = _robot()
    robot.reset(mode)
    target = robot.default_command()[:6]
    steps = round(20.0 / robot.model.opt.timestep)
    worst_position, worst_angle = 0.0, 0.0
    for i in range(steps):
        robot.step()
        if i % 400 == 399:
            state = robot.state()
            worst_position = max(worst_position, float(np.linalg.norm(state.body[:3] - target[:3])))
            worst_angle = max(worst_angle, float(np.abs(state.body[3:] - target[3:]).max()))
            assert state.body_error[0] < 0.01
    assert worst_position < 0.01
    assert worst_angle < math.radians(1.0)
    assert robot.mode == mode


def _rollout(seed: int) -> np.ndarray:
    robot = _robot()
    robot.reset("unimanual-right", np.random.default_rng(seed))
    command = robot.default_command()
    trace = []
    for k in range(6):
        command[4] = 0.02 * k
        command[18] = 0.3 * k
        robot.set_target(command)
        for _ in range(40):
            robot.step()
        trace.append(robot.data.qpos.copy())
    return np.array(trace)


def test_same_seed_gives_the_same_rollout_bitwise() -> None:
    first, second, other = _rollout(7), _rollout(7), _rollout(8)
    assert np.array_equal(first, second)
    assert not np.array_equal(first, other)


def test_a_second_reset_replays_the_first_episode_bitwise() -> None:
    robot = _robot()
    traces = []
    for _ in range(2):
        mujoco.mj_resetData(robot.model, robot.data)
        robot.reset("stance", np.random.default_rng(3))
        command = robot.default_command()
        command[2] -= 0.02
        robot.set_target(command)
        for _ in range(101):
            robot.step()
        traces.append(robot.data.qpos.copy())
    assert np.array_equal(traces[0], traces[1])
