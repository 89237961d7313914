"""The scripted scooping demonstrator: grasps the compound shovel, scoops, dumps and puts it back through the
human's teleoperation path (eq. 3)."""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman import geometry
from human2locoman.errors import ConfigError
from human2locoman.tasks.operators.motion import HandPath
from human2locoman.tasks.operators.scooping import HUMAN_SCOOP, ToolRig, handle_grasp
from human2locoman.tasks.registry import make_task
from human2locoman.tasks.scooping import Scooping

SEEDS = {"unimanual-right": range(1, 7), "unimanual-left": range(203, 209)}
AT_LEAST = 5
"""The human's demonstrations must do every substep in order on at least 5 of each mode's 6 seeds. Measured with
this loop on AMD (EPYC): right 30/30 (seeds 0-29), left 29/30 (200-229); on Intel (benchmarks/RESULTS.md): right
40/40, left 98/100."""


@pytest.mark.parametrize("mode", ["unimanual-right", "unimanual-left"])
def test_operator_grasps_scoops_dumps_and_puts_the_shovel_back(scenes, demonstrate_fully, mode: str) -> None:  # type: ignore[no-untyped-def]
    task, env = scenes("scooping", "human", mode)
    for demonstration in demonstrate_fully(task, env, SEEDS[mode], AT_LEAST):
        assert isinstance(demonstration.operator.rig, ToolRig)


def test_tool_rig_turns_the_hand_about_the_grasp_point(scenes) -> None:  # type: ignore[no-untyped-def]
    _, env = scenes("scooping", "human", "unimanual-right")
    env.reset(seed=0)
    turns = HandPath().add(0.0, np.zeros(3), False).hold(2.0).add(1.0, np.array([0.5, 0.0, 0.0]), False)
    rig = ToolRig(env, {"right": (1.57, 0.028)}, np.array([1.0, 0.0, 0.0]), turns)
    point = rig.rest("right") + np.array([0.1, 0.0, -0.1])
    flat, rolled = rig.wrist("right", point, 2.0), rig.wrist("right", point, 5.0)  # the pinch has turned by 2 s
    assert geometry.rotation_angle(flat[:3, :3], rolled[:3, :3]) == pytest.approx(0.5, abs=1e-6)
    in_hand = [geometry.transform_points(geometry.pose_inverse(pose), point[None])[0] for pose in (flat, rolled)]
    assert np.allclose(in_hand[0], in_hand[1])  # the grasp point stays where it is in the hand


def test_the_grasp_needs_a_handled_shovel() -> None:
    task = make_task("scooping", "human", "unimanual-right", object_set="robot")
    assert isinstance(task, Scooping)
    assert np.linalg.norm(handle_grasp(task.shovels[0])[:2]) < task.grasp_distance
    bare = make_task("scooping", "human", "unimanual-right")
    plain = bare.shovels[0].__class__(name="plank", shape="box", size=(0.08, 0.03, 0.005))
    with pytest.raises(ConfigError, match="plank"):
        handle_grasp(plain)


def test_a_scoop_motion_rejects_a_negative_clearance_a_back_off_short_of_the_gap_and_reversed_ranges() -> None:
    with pytest.raises(ConfigError, match="clearances"):
        replace(HUMAN_SCOOP, rim_clearance_m=0.0)
    with pytest.raises(ConfigError, match="back_off_m"):
        replace(HUMAN_SCOOP, wall_gap_m=0.01, back_off_m=0.005)
    with pytest.raises(ConfigError, match="range"):
        replace(HUMAN_SCOOP, dump_roll=(HUMAN_SCOOP.dump_roll[1], HUMAN_SCOOP.dump_roll[0] - 0.1))
