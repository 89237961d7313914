"""LocoMan's scripted scooping demonstrator, through eq. 1, the safety filter and the whole-body controller.

The robot stands on three legs, leans in (:class:`LeaningRig`) and holds the shovel's handle in its
forward-pointing gripper: it comes in from behind along the handle (a robot shovel's back plate stays below
the pads), closes on it over the shovel's centre of mass, carries the shovel to the litter box (raised on a
stand in the robot scene, in the gripper's reach), lowers the blade behind the clump, slides it almost to the
far wall (the clump rides onto the thin blade), tips it up and lifts it out, turns its torso toward the bin,
rolls the shovel over it, rolls it back and puts it back on its stand. The gripper holds the shovel rigidly, so every
pose of the tool is a turn of the gripper about its grasp point (:class:`GripperToolRig`).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from human2locoman import geometry
from human2locoman.contract import EEF_RPY
from human2locoman.tasks.base import EpisodePlan
from human2locoman.tasks.operators.motion import UP, HandPath, Style
from human2locoman.tasks.operators.rigs import LEAN_M, LeaningRig, PathOperator
from human2locoman.tasks.operators.scooping import (
    ScoopMotion,
    ToolPath,
    add_scoop_stroke,
    blade_edge_grasp,
    drawn_seconds,
    handle_grasp,
    plan_scoop,
    to_frame,
)
from human2locoman.tasks.scooping import Scooping, blade

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv

GRIP_ABOVE_M = 0.006
"""The gripper closes this far above the handle's centre (its pads, taller than the handle, clear the back plate
under it: a shovel for the robot has its plate below the handle) ..."""
GRIP_AHEAD_M = 0.0025
"""... and this far ahead of the handle's middle, over the shovel's centre of mass (the grip does not sag)."""
APPROACH_M = 0.06
"""The open gripper lines up this far behind the grasp point, then slides in along the handle ..."""
LIFT_M = 0.04
"""... and, closed, lifts the shovel this much off its stand."""
ROBOT_SCOOP = ScoopMotion(
    blade_lift_m=0.001, wall_gap_m=0.003, back_off_m=0.012, rim_clearance_m=0.03, dump_roll=(1.05, 1.2)
)
"""The robot's scoop (:class:`.scooping.ScoopMotion`): the blade stops short of the far wall (pressed into it,
the clump wedges and is flung out as the blade rises) and backs off further while tipping up; it is rolled
toward the bin."""
DUMP_SHORT_M = 0.025
"""The blade's centre stops this far short of the bin's centre (the rolled clump falls on toward it) ..."""
TORSO_YAW = 0.15
"""... with the torso turned this much (rad) toward the bin (the gripper reaches no further inward)."""


class GripperToolRig(LeaningRig):
    """:class:`LeaningRig` whose gripper holds a tool rigidly: ``turns`` is a path of ``(roll, yaw, pitch)``
    (rad) keyframes: the gripper, first levelled (its reset pose points a little up), yaws about the vertical,
    rolls about its pointing axis and pitches about the horizontal axis across it (positive: tip down). The
    eef site is the grasp point, so a turn changes only the wrist's rotation (eq. 1: ``R_eef = R_eef0 R_wrist``
    for a wrist that starts unrotated)."""

    def __init__(self, env: H2LEnv, lean_m: float, hand: str, turns: HandPath) -> None:
        super().__init__(env, lean_m)
        self.eef0 = geometry.rpy_to_matrix(np.asarray(self._p0[EEF_RPY[hand]], dtype=np.float64))
        pointing = -self.eef0[:, 2]
        self.axis = np.array([pointing[0], pointing[1], 0.0]) / np.linalg.norm(pointing[:2])
        self.across = np.cross(np.array([0.0, 0.0, 1.0]), self.axis)
        self.level_pitch = float(np.arctan2(pointing[2], np.linalg.norm(pointing[:2])))
        """How far (rad) the reset gripper points above the horizon: ``pitch = -level_pitch`` is its reset pose."""
        self.turns = turns

    def gripper_turn(self, t: float) -> np.ndarray:
        """``(3, 3)`` world rotation of the gripper from its reset pose at time ``t``."""
        roll, yaw, pitch = self.turns.at(t)[0]
        rolled = geometry.axis_angle_to_matrix(roll * self.axis)
        pitched = geometry.axis_angle_to_matrix((pitch + self.level_pitch) * self.across)
        return np.asarray(geometry.rot_z(yaw) @ rolled @ pitched)

    def wrist(self, hand: str, grasp_point: np.ndarray, t: float) -> np.ndarray:
        base = super().wrist(hand, grasp_point, t)
        return geometry.make_pose(self.eef0.T @ self.gripper_turn(t) @ self.eef0, base[:3, 3])


def scooping_robot_operator(task: Scooping, plan: EpisodePlan, env: H2LEnv) -> PathOperator:
    """LocoMan's demonstrator of ``plan`` in ``env`` (after ``env.reset`` with the plan's object poses)."""
    handle_grasp(plan.targets["shovel"])  # the shovel has a handle
    rng = np.random.default_rng([plan.seed, 0x5C1])
    hand = task.hand
    turns = HandPath()
    rig = GripperToolRig(env, float(rng.uniform(*LEAN_M)), hand, turns)
    style = Style.draw(rng, rig.hover, rig.reach_error_m, rig.carry_arc)
    path = ToolPath(rig.rest(hand), turns)
    path.turns.positions[0] = np.array([0.0, 0.0, -rig.level_pitch])
    to_unified = geometry.pose_inverse(env.agent.unified_frame)
    unified = partial(to_frame, to_unified)
    _plan_path(path, rig, task, plan, rng, style, unified)
    return PathOperator(rig, {hand: path.hand}, {hand: style})


def _plan_path(
    path: ToolPath,
    rig: GripperToolRig,
    task: Scooping,
    plan: EpisodePlan,
    rng: np.random.Generator,
    style: Style,
    unified: Callable[[np.ndarray], np.ndarray],
) -> None:
    """Keyframe ``path`` (world points through ``unified``) from its start: the whole demonstration."""
    shovel, clump = plan.targets["shovel"], plan.targets["litter"]
    blade_part, handle = blade(shovel), shovel.parts[-1]
    side = 1.0 if task.hand == "right" else -1.0
    lateral = side * (handle.size[1] + rig.pad_clearance_m - rig.pad_offset_m)  # the handle against the fixed pad
    grip_local = np.array(handle.pos) + np.array([GRIP_AHEAD_M, lateral, GRIP_ABOVE_M])
    yaw = float(plan.object_poses[shovel.name][5])
    bx = blade_part.size[0]
    seconds = drawn_seconds(rng, style)
    grasp_for = partial(blade_edge_grasp, blade_part, grip_local)
    rest = plan.object_poses[shovel.name]
    rest_grasp = rest[:3] + geometry.rot_z(yaw) @ grip_local
    behind = rest_grasp - APPROACH_M * geometry.rot_z(yaw)[:, 0]
    scoop = plan_scoop(ROBOT_SCOOP, task, plan, grasp_for, rng)
    toward_bin = float(np.sign(task.bin.center[1] - plan.object_poses[clump.name][1]))
    dump_at = np.array([task.bin.center[0] + bx, task.bin.center[1] - toward_bin * DUMP_SHORT_M, scoop.bin_top])
    over_bin = grasp_for(dump_at, 0.0)
    over_bin[2] = max(over_bin[2], scoop.scooped[2] + scoop.above_box[2])
    roll = -toward_bin * float(rng.uniform(*ROBOT_SCOOP.dump_roll))
    on_stand, aligned, held = (0.0, yaw, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, scoop.carry)

    path.add(seconds(1.0), unified(behind + style.hover_m * UP), False, on_stand)
    path.add(seconds(0.5), unified(behind), True, on_stand).hold(style.pause_s, True)
    path.add(seconds(0.8), unified(rest_grasp), True, on_stand).hold(0.15, True)
    path.hold(seconds(0.8), False).hold(style.pause_s, False)
    path.add(seconds(0.6), unified(rest_grasp + LIFT_M * UP), False, on_stand)
    path.add(seconds(1.0), unified(scoop.start + scoop.above_box), False, aligned)
    add_scoop_stroke(path, scoop, 0.0, seconds, style.pause_s, unified)
    rig.turn(toward_bin * TORSO_YAW, path.hand.end_s)
    path.add(seconds(1.4), unified(over_bin), False, held).hold(style.pause_s, False)
    path.add(seconds(0.8), unified(over_bin), False, (roll, 0.0, scoop.carry)).hold(seconds(0.6), False)
    path.add(seconds(0.8), unified(over_bin), False, aligned)
    rig.turn(0.0, path.hand.end_s)
    path.add(seconds(1.2), unified(rest_grasp + np.array([0.0, 0.0, over_bin[2] - rest_grasp[2]])), False, on_stand)
    path.add(seconds(0.8), unified(rest_grasp + 0.002 * UP), False, on_stand).hold(style.pause_s, False)
    path.hold(seconds(0.5), True).hold(0.2, True)
    path.add(seconds(0.7), unified(behind), True, on_stand)
