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

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from human2locoman import geometry
from human2locoman.errors import ConfigError
from human2locoman.sim.scene import GeomPart
from human2locoman.tasks.base import EpisodePlan, Item
from human2locoman.tasks.operators.motion import UP, HandPath, Style
from human2locoman.tasks.operators.rigs import HumanRig, PathOperator
from human2locoman.tasks.scooping import Scooping, blade

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv

GRIP_ALONG = 0.1
"""The pinch holds the handle this fraction of its half length ahead of its middle (toward the blade, over
the shovel's centre of mass)."""


@dataclass(frozen=True)
class ScoopMotion:
    """How a demonstrator scoops (m; rad ranges drawn per episode). The blade's front edge starts ``clearance_m``
    behind the clump and slides ``blade_lift_m`` above the litter box's floor, tipped down by ``scoop_pitch`` (a
    ramp for the clump), until it is ``wall_gap_m`` from the far wall (the clump, pushed ahead, is stopped by the
    wall and rides up onto the blade); there the blade tips up to ``carry_pitch`` while backing off to
    ``back_off_m`` from the wall and rising ``rise_m`` (the clump rolls back onto it, against the back plate) and
    stays so until it is over the bin. Carried, the blade's lowest point passes ``rim_clearance_m`` over a rim;
    over the bin the shovel is rolled by ``dump_roll``. The defaults are what both embodiments share."""

    blade_lift_m: float
    wall_gap_m: float
    back_off_m: float
    rim_clearance_m: float
    dump_roll: tuple[float, float]
    clearance_m: float = 0.012
    scoop_pitch: tuple[float, float] = (0.0, 0.04)
    rise_m: float = 0.008
    carry_pitch: tuple[float, float] = (-0.2, -0.14)

    def __post_init__(self) -> None:
        if min(self.blade_lift_m, self.wall_gap_m, self.rise_m) < 0 or min(self.clearance_m, self.rim_clearance_m) <= 0:
            raise ConfigError(f"scoop motion: clearances must be positive, lifts and gaps >= 0, got {self}")
        if self.back_off_m < self.wall_gap_m:
            raise ConfigError(f"scoop motion: back_off_m must be at least wall_gap_m, got {self}")
        if any(low > high for low, high in (self.dump_roll, self.scoop_pitch, self.carry_pitch)):
            raise ConfigError(f"scoop motion: each range must be (low, high), got {self}")


HUMAN_SCOOP = ScoopMotion(
    blade_lift_m=0.0005, wall_gap_m=0.0, back_off_m=0.002, rim_clearance_m=0.035, dump_roll=(1.0, 1.15)
)
"""The human's scoop: the blade slides on into the far wall (the hand gives, the wall stops the blade)."""


@dataclass(frozen=True)
class Scoop:
    """One episode's scoop in world grasp points ``(3,)`` (see :func:`plan_scoop`): the stroke's ``start`` behind
    the clump and ``end`` at the wall, tipped down by ``pitch``; ``scooped``, tipped up by ``carry`` (rad);
    ``above_box (3,)`` the lift that carries the blade over the litter box's rim, ``bin_top`` the height (m) it
    passes the bin's rim at."""

    pitch: float
    carry: float
    start: np.ndarray
    end: np.ndarray
    scooped: np.ndarray
    above_box: np.ndarray
    bin_top: float


class ToolRig(HumanRig):
    """:class:`HumanRig` for a hand that holds a tool rigidly: ``turns`` is a path of ``(roll, yaw, pitch)``
    (rad) keyframes (a :class:`HandPath` on the hand's own clock) by which the wrist turns about the grasp
    point: it yaws about the vertical, rolls about the tool's resting long axis ``axis (3,)`` (unified frame)
    and pitches about the horizontal axis across it (positive: the tool's tip down)."""

    def __init__(self, env: H2LEnv, pinches: dict[str, tuple[float, float]], axis: np.ndarray, turns: HandPath) -> None:
        super().__init__(env, pinches)
        self.axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
        self.across = np.cross(UP, self.axis)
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


def drawn_seconds(rng: np.random.Generator, style: Style) -> Callable[[float], float]:
    """A segment's duration (s) from its ``base`` one: varied +-10% by ``rng`` at each call, at ``style``'s speed."""

    def seconds(base: float) -> float:
        return base * float(rng.uniform(0.9, 1.1)) / style.speed

    return seconds


def plan_scoop(
    motion: ScoopMotion,
    task: Scooping,
    plan: EpisodePlan,
    grasp_for: Callable[[np.ndarray, float], np.ndarray],
    rng: np.random.Generator,
) -> Scoop:
    """The scoop of ``plan``'s clump by ``motion`` (its pitches drawn from ``rng``, the scoop's first then the
    carry's); ``grasp_for(edge (3,), pitch)`` is the world grasp point that puts the blade's front edge at
    ``edge`` (:func:`blade_edge_grasp`)."""
    clump = plan.targets["litter"]
    litter = plan.object_poses[clump.name][:3]
    floor = task.litter_box.z + motion.blade_lift_m
    pitch = float(rng.uniform(*motion.scoop_pitch))
    start = grasp_for(np.array([litter[0] - clump.radius - motion.clearance_m, litter[1], floor]), pitch)
    far_wall = task.litter_box.center[0] + task.litter_box.half[0]
    end = grasp_for(np.array([far_wall - motion.wall_gap_m, litter[1], floor]), pitch)
    carry = float(rng.uniform(*motion.carry_pitch))
    scooped = grasp_for(np.array([far_wall - motion.back_off_m, litter[1], floor + motion.rise_m]), carry)
    above_box = (task.litter_box.height + motion.rim_clearance_m) * UP
    bin_top = task.bin.z + task.bin.height + motion.rim_clearance_m
    return Scoop(pitch, carry, start, end, scooped, above_box, bin_top)


def add_scoop_stroke(
    path: ToolPath,
    scoop: Scoop,
    yaw: float,
    seconds: Callable[[float], float],
    pause_s: float,
    unified: Callable[[np.ndarray], np.ndarray],
) -> None:
    """Keyframe ``path`` from over ``scoop.start``: the tipped blade down into the box behind the clump, along
    its floor to the wall, tipped up there and lifted out of the box, the tool yawed by ``yaw`` throughout
    (``unified`` maps world points into the path's frame)."""
    tipped, held = (0.0, yaw, scoop.pitch), (0.0, yaw, scoop.carry)
    path.add(seconds(0.5), unified(scoop.start + 0.3 * scoop.above_box), False, tipped).hold(pause_s, False)
    path.add(seconds(0.5), unified(scoop.start), False, tipped).hold(0.2, False)
    path.add(seconds(1.4), unified(scoop.end), False, tipped).hold(pause_s, False)
    path.add(seconds(0.7), unified(scoop.scooped), False, held).hold(0.2, False)
    path.add(seconds(1.0), unified(scoop.scooped + scoop.above_box), False, held)


def scooping_operator(task: Scooping, plan: EpisodePlan, env: H2LEnv) -> PathOperator:
    """The human's demonstrator of ``plan`` in ``env`` (after ``env.reset`` with the plan's object poses)."""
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
    path: ToolPath,
    task: Scooping,
    plan: EpisodePlan,
    rng: np.random.Generator,
    style: Style,
    unified: Callable[[np.ndarray], np.ndarray],
) -> None:
    """Keyframe ``path`` (unified frame) from its start: the whole demonstration."""
    shovel = plan.targets["shovel"]
    blade_part, grip_local = blade(shovel), handle_grasp(shovel)
    yaw = float(plan.object_poses[shovel.name][5])
    bx = blade_part.size[0]
    seconds = drawn_seconds(rng, style)
    grasp_for = partial(blade_edge_grasp, blade_part, grip_local)
    rest = plan.object_poses[shovel.name]
    rest_grasp = rest[:3] + geometry.rot_z(yaw) @ grip_local
    hover, lift = style.hover_m, HumanRig.lift_m * 0.6
    forward = -float(geometry.wrap_angle(yaw))
    scoop = plan_scoop(HUMAN_SCOOP, task, plan, grasp_for, rng)
    over_bin = grasp_for(np.array([task.bin.center[0] + bx, task.bin.center[1], scoop.bin_top]), 0.0)
    roll = float(rng.uniform(*HUMAN_SCOOP.dump_roll)) * (1.0 if rng.random() < 0.5 else -1.0)
    missed = rest_grasp + np.array([*style.reach_error_m, hover])
    flat, pointed, held = (0.0, 0.0, 0.0), (0.0, forward, 0.0), (0.0, forward, scoop.carry)

    path.add(seconds(1.0), unified(missed), True, flat).add(seconds(0.35), unified(rest_grasp + hover * UP), True, flat)
    path.hold(style.pause_s).add(seconds(0.6), unified(rest_grasp), True, flat).hold(0.15)
    path.hold(seconds(0.8), False).hold(style.pause_s, False)
    path.add(seconds(0.5), unified(rest_grasp + lift * UP), False, flat)
    path.add(seconds(0.8), unified(scoop.start + scoop.above_box), False, pointed)
    add_scoop_stroke(path, scoop, forward, seconds, style.pause_s, unified)
    path.add(seconds(1.4), unified(over_bin), False, held).hold(style.pause_s, False)
    path.add(seconds(0.8), unified(over_bin), False, (roll, forward, scoop.carry)).hold(seconds(0.6), False)
    path.add(seconds(0.8), unified(over_bin), False, pointed)
    path.add(seconds(1.0), unified(np.array([*rest_grasp[:2], over_bin[2]])), False, flat)
    path.add(seconds(0.6), unified(rest_grasp + hover * UP), False, flat).hold(style.pause_s, False)
    path.add(seconds(0.6), unified(rest_grasp + 0.002 * UP), False, flat).hold(0.15, False)
    path.hold(seconds(0.4), True).hold(0.2, True)
    path.add(seconds(0.5), unified(rest_grasp + hover * UP), True, flat)
