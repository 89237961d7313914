"""The scripted scooping demonstrator: grasp the shovel's handle, scoop the clump, tilt over the bin, put it back.

The human pinches the handle (the shovel's last part) from above across its narrow side, lifts the
shovel, turns it to point forward and lowers the blade onto the litter box's floor behind the clump; it
pushes the clump to the far wall and slides the blade under it there (the wall holds the round clump,
which rides up the thin blade's edge), lifts it out of the box,
carries it over the bin, rolls the shovel about its length until the clump falls over a lip, rolls it
back and puts the shovel down where it was. The hand holds the shovel rigidly, so every pose of the tool
is a pose of the hand about the grasp point (:class:`ToolRig`). Each episode draws a :class:`Style`
(speed, pauses, approach height, reach error corrected before closing in, tremor) and its own tilt and
timing from its seed.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import numpy as np

from human2locoman import geometry
from human2locoman.errors import ConfigError
from human2locoman.sim.scene import GeomPart
from human2locoman.tasks.base import EpisodePlan, Item
from human2locoman.tasks.operators.motion import HandPath, Style
from human2locoman.tasks.operators.rigs import HumanRig, PathOperator
from human2locoman.tasks.scooping import Scooping, blade

GRIP_ALONG = 0.1
"""The pinch holds the handle this fraction of its half length ahead of its middle (toward the blade, over
the shovel's centre of mass)."""
SCOOP_CLEARANCE_M = 0.012
"""The blade's front edge starts this far behind the clump."""
WALL_PRESS_M = 0.0
"""The blade slides on until its front edge would be this far into the litter box's far wall (the hand gives,
the wall stops the blade): the clump, pushed ahead, is stopped by the wall and rides up onto the blade."""
BLADE_LIFT_M = 0.0005
"""The blade's front edge slides this high above the litter box's floor ..."""
SCOOP_PITCH = (0.0, 0.04)
"""... with the blade tipped down this much (rad, drawn per episode), a ramp for the clump."""
SCOOP_RISE_M = 0.008
"""At the wall the blade tips up while rising this much: the clump rolls back onto it, against the back plate ..."""
CARRY_PITCH = (-0.2, -0.14)
"""... and the blade stays tipped up this much (rad, drawn per episode) until it is over the bin."""
RIM_CLEARANCE_M = 0.035
"""Carried, the blade's lowest point passes this high over a rim."""
DUMP_ROLL = (1.0, 1.15)
"""How far the shovel is rolled over the bin (rad, drawn per episode)."""


class ToolRig(HumanRig):
    """:class:`HumanRig` for a hand that holds a tool rigidly: ``turns`` is a path of ``(roll, yaw, pitch)``
    (rad) keyframes (a :class:`HandPath` on the hand's own clock) by which the wrist turns about the grasp
    point: it yaws about the vertical, rolls about the tool's resting long axis ``axis (3,)`` (unified frame)
    and pitches about the horizontal axis across it (positive: the tool's tip down)."""

    def __init__(self, env: Any, pinches: dict[str, tuple[float, float]], axis: np.ndarray, turns: HandPath) -> None:
        super().__init__(env, pinches)
        self.axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
        self.across = np.cross(np.array([0.0, 0.0, 1.0]), self.axis)
        self.turns = turns

    def turn(self, t: float) -> np.ndarray:
        """``(3, 3)`` the rotation of the hand (and of the tool) from its resting pose at time ``t``."""
        roll, yaw, pitch = self.turns.at(t)[0]
        rolled = geometry.axis_angle_to_matrix(roll * self.axis) @ geometry.axis_angle_to_matrix(pitch * self.across)
        return np.asarray(geometry.rot_z(yaw) @ rolled)

    def wrist(self, hand: str, grasp_point: np.ndarray, t: float) -> np.ndarray:
        base = super().wrist(hand, grasp_point, t)
        turn = self.turn(t)
        return geometry.make_pose(turn @ base[:3, :3], grasp_point - turn @ (grasp_point - base[:3, 3]))


class ToolPath:
    """The grasp point's :class:`HandPath` and the tool's turns ``(roll, yaw, pitch)``, keyframed together."""

    def __init__(self, start: np.ndarray, turns: HandPath) -> None:
        self.hand = HandPath().add(0.0, start, True)
        self.turns = turns.add(0.0, np.zeros(3), True)

    def add(
        self, duration_s: float, position: np.ndarray, grip_open: bool, turn: tuple[float, float, float]
    ) -> ToolPath:
        self.hand.add(duration_s, position, grip_open)
        self.turns.add(duration_s, np.asarray(turn, dtype=np.float64), grip_open)
        return self

    def hold(self, duration_s: float, grip_open: bool | None = None) -> ToolPath:
        self.hand.hold(duration_s, grip_open)
        self.turns.hold(duration_s, grip_open)
        return self


def handle_grasp(shovel: Item) -> np.ndarray:
    """``(3,)`` the grasp point on ``shovel``'s handle (its last part) in the shovel's body frame."""
    if len(shovel.parts) < 2:
        raise ConfigError(f"scooping: shovel {shovel.name} needs parts (blade first, handle last) to be demonstrated")
    handle = shovel.parts[-1]
    return np.array(handle.pos) + np.array([GRIP_ALONG * handle.size[0], 0.0, 0.0])


def to_frame(transform: np.ndarray, point: np.ndarray) -> np.ndarray:
    """``point (3,)`` mapped by the ``(4, 4)`` ``transform`` (e.g. world -> unified frame)."""
    return geometry.transform_points(transform, np.asarray(point, dtype=np.float64)[None])[0]


def blade_edge_grasp(blade_part: GeomPart, grip_local: np.ndarray, edge: np.ndarray, pitch: float) -> np.ndarray:
    """``(3,)`` world grasp point (``grip_local`` in the shovel's frame) that puts the middle of the blade's bottom
    front edge at ``edge`` with the tool pointing along +x, pitched by ``pitch`` (tip down)."""
    bx, _, bz = blade_part.size
    rotation = geometry.rot_y(pitch)
    origin = edge - rotation @ (np.asarray(blade_part.pos) + np.array([bx, 0.0, -bz]))
    return np.asarray(origin + rotation @ grip_local)


def scooping_operator(task: Scooping, plan: EpisodePlan, env: Any) -> PathOperator:
    """The demonstrator of ``plan`` in ``env`` (after ``env.reset`` with the plan's object poses); LocoMan's is
    :func:`.scooping_robot.scooping_robot_operator`."""
    if env.config.embodiment != "human":
        from human2locoman.tasks.operators.scooping_robot import scooping_robot_operator

        return scooping_robot_operator(task, plan, env)
    rng = np.random.default_rng([plan.seed, 0x5C0])
    shovel, hand = plan.targets["shovel"], task.hand
    yaw = float(plan.object_poses[shovel.name][5])
    to_unified = geometry.pose_inverse(env.agent.unified_frame)
    unified = partial(to_frame, to_unified)
    handle_grasp(shovel)  # the shovel has a handle
    handle_width = 2.0 * shovel.parts[-1].size[1]
    pinch_yaw = yaw + (np.pi / 2.0 if hand == "right" else -np.pi / 2.0)  # pinch across the handle, turning inward
    style = Style.draw(rng, HumanRig.hover, HumanRig.reach_error_m, HumanRig.carry_arc)
    turns = HandPath()
    axis = to_unified[:3, :3] @ np.array([np.cos(yaw), np.sin(yaw), 0.0])
    rig = ToolRig(env, {hand: (pinch_yaw, handle_width)}, axis, turns)
    path = ToolPath(rig.rest(hand), turns)
    _plan_path(path, task, plan, rng, style, unified)
    return PathOperator(rig, {hand: path.hand}, {hand: style})


def _plan_path(
    path: ToolPath, task: Scooping, plan: EpisodePlan, rng: np.random.Generator, style: Style, unified: Any
) -> None:
    """Keyframe ``path`` (unified frame) from its start: the whole demonstration."""
    shovel, clump = plan.targets["shovel"], plan.targets["litter"]
    blade_part, grip_local = blade(shovel), handle_grasp(shovel)
    yaw = float(plan.object_poses[shovel.name][5])
    bx = blade_part.size[0]

    def seconds(base: float) -> float:
        return base * float(rng.uniform(0.9, 1.1)) / style.speed

    grasp_for = partial(blade_edge_grasp, blade_part, grip_local)

    up = np.array([0.0, 0.0, 1.0])
    rest = plan.object_poses[shovel.name]
    rest_grasp = rest[:3] + geometry.rot_z(yaw) @ grip_local
    hover, lift = style.hover_m, HumanRig.lift_m * 0.6
    forward = -float(geometry.wrap_angle(yaw))
    litter = plan.object_poses[clump.name][:3]
    floor = task.litter_box.z + BLADE_LIFT_M
    pitch = float(rng.uniform(*SCOOP_PITCH))
    scoop_start = grasp_for(np.array([litter[0] - clump.radius - SCOOP_CLEARANCE_M, litter[1], floor]), pitch)
    far_wall = task.litter_box.center[0] + task.litter_box.half[0]
    scoop_end = grasp_for(np.array([far_wall + WALL_PRESS_M, litter[1], floor]), pitch)
    carry = float(rng.uniform(*CARRY_PITCH))
    scooped = grasp_for(np.array([far_wall - 0.002, litter[1], floor + SCOOP_RISE_M]), carry)
    above_box = (task.litter_box.height + RIM_CLEARANCE_M) * up
    bin_top = task.bin.z + task.bin.height + RIM_CLEARANCE_M
    over_bin = grasp_for(np.array([task.bin.center[0] + bx, task.bin.center[1], bin_top]), 0.0)
    roll = float(rng.uniform(*DUMP_ROLL)) * (1.0 if rng.random() < 0.5 else -1.0)
    missed = rest_grasp + np.array([*style.reach_error_m, hover])
    flat, pointed, tipped, held = (0.0, 0.0, 0.0), (0.0, forward, 0.0), (0.0, forward, pitch), (0.0, forward, carry)

    path.add(seconds(1.0), unified(missed), True, flat).add(seconds(0.35), unified(rest_grasp + hover * up), True, flat)
    path.hold(style.pause_s).add(seconds(0.6), unified(rest_grasp), True, flat).hold(0.15)
    path.hold(seconds(0.8), False).hold(style.pause_s, False)
    path.add(seconds(0.5), unified(rest_grasp + lift * up), False, flat)
    path.add(seconds(0.8), unified(scoop_start + above_box), False, pointed)
    path.add(seconds(0.5), unified(scoop_start + 0.3 * above_box), False, tipped).hold(style.pause_s, False)
    path.add(seconds(0.5), unified(scoop_start), False, tipped).hold(0.2, False)
    path.add(seconds(1.4), unified(scoop_end), False, tipped).hold(style.pause_s, False)
    path.add(seconds(0.7), unified(scooped), False, held).hold(0.2, False)
    path.add(seconds(1.0), unified(scooped + above_box), False, held)
    path.add(seconds(1.4), unified(over_bin), False, held).hold(style.pause_s, False)
    path.add(seconds(0.8), unified(over_bin), False, (roll, forward, carry)).hold(seconds(0.6), False)
    path.add(seconds(0.8), unified(over_bin), False, pointed)
    path.add(seconds(1.0), unified(np.array([*rest_grasp[:2], over_bin[2]])), False, flat)
    path.add(seconds(0.6), unified(rest_grasp + hover * up), False, flat).hold(style.pause_s, False)
    path.add(seconds(0.6), unified(rest_grasp + 0.002 * up), False, flat).hold(0.15, False)
    path.hold(seconds(0.4), True).hold(0.2, True)
    path.add(seconds(0.5), unified(rest_grasp + hover * up), True, flat)
