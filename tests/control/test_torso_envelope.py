"""The unimanual torso command envelope (gripper held): what the safety filter accepts and which check binds."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from human2locoman.control.modes import TORSO_RPY_RANGE, torso_envelope
from human2locoman.errors import ConfigError
from human2locoman.sim.robot import SCENE_XML, LocoManRobot

MARGIN = 0.005
"""How far inside / beyond a stated bound the probes are (rad)."""


def _check(robot: LocoManRobot, axis: int, value: float) -> list[str]:
    command = robot.default_command()
    command[3 + axis] = value
    return robot.safety.check(robot._command_to_targets(command), robot.data.qpos).failed


@pytest.mark.parametrize("mode", ["unimanual-right", "unimanual-left"])
def test_envelope_is_accepted_inside_and_its_binding_check_rejects_beyond(mode: str) -> None:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    robot = LocoManRobot(model, mujoco.MjData(model))
    robot.reset(mode)
    arm = mode.removeprefix("unimanual-")
    expected = {1: f"singular_{arm}", 2: "joint_limit"}
    for axis, (low, high) in enumerate(torso_envelope(mode)):
        for bound, reference in ((low, -TORSO_RPY_RANGE[axis]), (high, TORSO_RPY_RANGE[axis])):
            inside = bound - np.sign(bound) * MARGIN if abs(bound) < abs(reference) else bound
            assert _check(robot, axis, inside) == [], (mode, axis, inside)
            if abs(bound) < abs(reference):
                failed = _check(robot, axis, bound + np.sign(bound) * MARGIN)
                assert expected[axis] in failed, (mode, axis, bound, failed)
            else:
                assert bound == pytest.approx(reference)


def test_envelope_of_the_left_arm_mirrors_the_right_and_bimanual_has_none() -> None:
    right, left = torso_envelope("unimanual-right"), torso_envelope("unimanual-left")
    assert left[1] == right[1]
    assert left[0] == (-right[0][1], -right[0][0])
    assert left[2] == (-right[2][1], -right[2][0])
    with pytest.raises(ConfigError, match="unimanual"):
        torso_envelope("bimanual")
