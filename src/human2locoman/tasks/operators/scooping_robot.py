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

from functools import partial
from typing import Any

import numpy as np

from human2locoman import geometry
from human2locoman.tasks.base import EpisodePlan
from human2locoman.tasks.operators.motion import HandPath, Style
from human2locoman.tasks.operators.rigs import PathOperator
from human2locoman.tasks.operators.scooping import ToolPath, blade_edge_grasp, handle_grasp, to_frame
from human2locoman.tasks.operators.shoe_rack import LEAN_M, LeaningRig
from human2locoman.tasks.scooping import Scooping, blade
from human2locoman.teleop.xr import HANDS

GRIP_ABOVE_M = 0.006
"""The gripper closes this far above the handle's centre (its pads, taller than the handle, clear the back plate
under it: a shovel for the robot has its plate below the handle) ..."""
GRIP_AHEAD_M = 0.0025
"""... and this far ahead of the handle's middle, over the shovel's centre of mass (the grip does not sag)."""
APPROACH_M = 0.06
"""The open gripper lines up this far behind the grasp point, then slides in along the handle ..."""
LIFT_M = 0.04
"""... and, closed, lifts the shovel this much off its stand."""
SCOOP_CLEARANCE_M = 0.012
BLADE_LIFT_M = 0.001
SCOOP_PITCH = (0.0, 0.04)
SCOOP_RISE_M = 0.008
CARRY_PITCH = (-0.2, -0.14)
RIM_CLEARANCE_M = 0.03
DUMP_ROLL = (1.05, 1.2)
"""As the human's (:mod:`.scooping`): the blade's front edge starts behind the clump, slides this high over
the floor, tipped down this much (rad); at the wall it tips up and rises; it is carried this much tipped up,
its lowest point this high over rims, and rolled this much (rad, toward the bin) to dump."""
WALL_GAP_M = 0.003
"""The blade slides on until its front edge is this far from the far wall (pressed into it, the clump wedges
and is flung out as the blade rises) ..."""
BACK_OFF_M = 0.012
"""... and backs off to this far from it while tipping up."""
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

    def __init__(self, env: Any, lean_m: float, hand: str, turns: HandPath) -> None:
        super().__init__(env, lean_m)
        i = HANDS.index(hand)
        self.eef0 = geometry.rpy_to_matrix(np.asarray(self._p0[9 + 6 * i : 12 + 6 * i], dtype=np.float64))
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


def scooping_robot_operator(task: Scooping, plan: EpisodePlan, env: Any) -> PathOperator:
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
    unified: Any,
) -> None:
    """Keyframe ``path`` (world points through ``unified``) from its start: the whole demonstration."""
    shovel, clump = plan.targets["shovel"], plan.targets["litter"]
    blade_part, handle = blade(shovel), shovel.parts[-1]
    side = 1.0 if task.hand == "right" else -1.0
    lateral = side * (handle.size[1] + rig.pad_clearance_m - rig.pad_offset_m)  # the handle against the fixed pad
    grip_local = np.array(handle.pos) + np.array([GRIP_AHEAD_M, lateral, GRIP_ABOVE_M])
    yaw = float(plan.object_poses[shovel.name][5])
    bx = blade_part.size[0]

    def seconds(base: float) -> float:
        return base * float(rng.uniform(0.9, 1.1)) / style.speed

    grasp_for = partial(blade_edge_grasp, blade_part, grip_local)

    up = np.array([0.0, 0.0, 1.0])
    rest = plan.object_poses[shovel.name]
    rest_grasp = rest[:3] + geometry.rot_z(yaw) @ grip_local
    behind = rest_grasp - APPROACH_M * geometry.rot_z(yaw)[:, 0]
    litter = plan.object_poses[clump.name][:3]
    floor = task.litter_box.z + BLADE_LIFT_M
    pitch = float(rng.uniform(*SCOOP_PITCH))
    scoop_start = grasp_for(np.array([litter[0] - clump.radius - SCOOP_CLEARANCE_M, litter[1], floor]), pitch)
    far_wall = task.litter_box.center[0] + task.litter_box.half[0]
    scoop_end = grasp_for(np.array([far_wall - WALL_GAP_M, litter[1], floor]), pitch)
    carry = float(rng.uniform(*CARRY_PITCH))
    scooped = grasp_for(np.array([far_wall - BACK_OFF_M, litter[1], floor + SCOOP_RISE_M]), carry)
    above_box = (task.litter_box.height + RIM_CLEARANCE_M) * up
    bin_top = task.bin.z + task.bin.height + RIM_CLEARANCE_M
    toward_bin = float(np.sign(task.bin.center[1] - litter[1]))
    dump_at = np.array([task.bin.center[0] + bx, task.bin.center[1] - toward_bin * DUMP_SHORT_M, bin_top])
    over_bin = grasp_for(dump_at, 0.0)
    over_bin[2] = max(over_bin[2], scooped[2] + above_box[2])
    roll = -toward_bin * float(rng.uniform(*DUMP_ROLL))
    on_stand, aligned = (0.0, yaw, 0.0), (0.0, 0.0, 0.0)
    tipped, held = (0.0, 0.0, pitch), (0.0, 0.0, carry)

    path.add(seconds(1.0), unified(behind + style.hover_m * up), False, on_stand)
    path.add(seconds(0.5), unified(behind), True, on_stand).hold(style.pause_s, True)
    path.add(seconds(0.8), unified(rest_grasp), True, on_stand).hold(0.15, True)
    path.hold(seconds(0.8), False).hold(style.pause_s, False)
    path.add(seconds(0.6), unified(rest_grasp + LIFT_M * up), False, on_stand)
    path.add(seconds(1.0), unified(scoop_start + above_box), False, aligned)
    path.add(seconds(0.5), unified(scoop_start + 0.3 * above_box), False, tipped).hold(style.pause_s, False)
    path.add(seconds(0.5), unified(scoop_start), False, tipped).hold(0.2, False)
    path.add(seconds(1.4), unified(scoop_end), False, tipped).hold(style.pause_s, False)
    path.add(seconds(0.7), unified(scooped), False, held).hold(0.2, False)
    path.add(seconds(1.0), unified(scooped + above_box), False, held)
    rig.turn(toward_bin * TORSO_YAW, path.hand.end_s)
    path.add(seconds(1.4), unified(over_bin), False, held).hold(style.pause_s, False)
    path.add(seconds(0.8), unified(over_bin), False, (roll, 0.0, carry)).hold(seconds(0.6), False)
    path.add(seconds(0.8), unified(over_bin), False, aligned)
    rig.turn(0.0, path.hand.end_s)
    path.add(seconds(1.2), unified(rest_grasp + np.array([0.0, 0.0, over_bin[2] - rest_grasp[2]])), False, on_stand)
    path.add(seconds(0.8), unified(rest_grasp + 0.002 * up), False, on_stand).hold(style.pause_s, False)
    path.hold(seconds(0.5), True).hold(0.2, True)
    path.add(seconds(0.7), unified(behind), True, on_stand)
