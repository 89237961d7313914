"""LocoMan's scripted pouring demonstrator (sitting, both grippers), through eq. 1 and the whole-body controller.

Both grippers come down from above over their cups (on a narrow bench under the resting grippers), close
gently across them below the rim (the jaws close along y) and lift them. The source's hand parks its cup a
little outward (both front legs near the middle collide); the receiver is put down in the middle and let go,
and its hand goes back to rest. The source is carried over the receiver and rolled *outward* past the
horizontal about the forward axis through its grasp point (inward the sitting robot rolls only ~57 deg, and a
ball leaves a cup only past 90 deg), so that its low lip lies over the receiver's mouth; the ball rolls out and
drops in. It rolls back, goes back to its spot and is put down.

:class:`RollingRig` turns the XR wrist so that the gripper rolls about a world axis while the grasp point stays
on the path (eq. 1 maps the wrist's rotation relative to its reset onto the gripper's reset orientation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from human2locoman import geometry
from human2locoman.tasks.base import EpisodePlan, Item
from human2locoman.tasks.operators.motion import Style
from human2locoman.tasks.operators.pouring import FORWARD, UP, Choreography, TiltPath
from human2locoman.tasks.operators.rigs import PathOperator, RobotRig, pinch_for_angle
from human2locoman.tasks.pouring import Pouring

OPEN_GRIP_RAD = 1.0
"""The gripper opens only this far (about 2 cm clear of a cup's side): wider, the swinging jaw sweeps into the
robot's own legs near the middle."""
HOLD_GRIP_RAD = 0.25
"""The gripper closes to this (rad): a little inside a cup's width, so the pads hold it gently (squeezed hard, the
not quite parallel pads push it out of the jaws once it is turned over)."""
HANDS: tuple[str, str] = ("right", "left")
INWARD: dict[str, np.ndarray] = {"right": np.array([0.0, 1.0, 0.0]), "left": np.array([0.0, -1.0, 0.0])}
"""Each hand's inward direction (unit, unified frame)."""


@dataclass(frozen=True)
class RobotPourStyle:
    """How LocoMan holds and pours (m, rad, s): it grips ``grip_below_rim`` under the rim and ``grip_behind_m``
    ahead of the cup's axis, lifts by ``lift_m``; the source is parked ``park_outward_m`` outward; the receiver is
    put down ``station_y_m`` to its own side of the middle. The source comes ``clearance_m`` over the receiver's
    rim, then its low lip ``lip_above_m`` over that rim and ``lip_back_m`` to the source's side of the receiver's
    axis (the ball keeps going outward as it falls), ``seated_behind_m`` further forward (a held cup sits that
    far behind the grasp point, pressed towards the palm), rolled outward by ``tilt`` (drawn) over ``tilt_s``."""

    grip_below_rim: float = 0.012
    grip_behind_m: float = 0.003
    lift_m: float = 0.055
    station_y_m: tuple[float, float] = (0.0, 0.01)
    lip_above_m: tuple[float, float] = (0.017, 0.021)
    lip_back_m: float = 0.01
    seated_behind_m: float = 0.014
    park_outward_m: tuple[float, float] = (0.04, 0.05)
    clearance_m: float = 0.02
    tilt: tuple[float, float] = (1.74, 1.8)
    tilt_s: float = 2.0


ROBOT_POUR = RobotPourStyle()


class RollingRig(RobotRig):
    """:class:`RobotRig` whose grippers also roll by their :class:`TiltPath` (``tilts[hand]``; none: no roll),
    a world-axis rotation of the gripper about its grasp point."""

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.tilts: dict[str, TiltPath] = {}
        self._reset_rotations = {
            hand: geometry.rpy_to_matrix(self._p0[9 + 6 * i : 12 + 6 * i]) for i, hand in enumerate(HANDS)
        }

    def wrist(self, hand: str, grasp_point: np.ndarray, t: float) -> np.ndarray:
        pose = super().wrist(hand, grasp_point, t)
        if hand not in self.tilts:
            return pose
        reset = self._reset_rotations[hand]
        return geometry.make_pose(reset.T @ self.tilts[hand].rotation(t) @ reset, pose[:3, 3])

    def pinch(self, grip_open: bool) -> float:
        angle = OPEN_GRIP_RAD if grip_open else HOLD_GRIP_RAD
        return pinch_for_angle(self.mapping, angle)


def robot_pouring_operator(task: Pouring, plan: EpisodePlan, env: Any) -> PathOperator:
    """LocoMan's demonstrator of ``plan`` in ``env`` (after ``env.reset`` with the plan's object poses)."""
    rng = np.random.default_rng([plan.seed, 0x9048])
    pour = ROBOT_POUR
    cups: dict[str, Item] = {hand: plan.targets[hand] for hand in HANDS}
    source = next(hand for hand, cup in cups.items() if cup.name == plan.targets["source"].name)
    receiver = "left" if source == "right" else "right"
    centres = {hand: np.asarray(env.object_pose(cup.name)[:3]) for hand, cup in cups.items()}
    rig = RollingRig(env)
    grasps = {
        hand: rig.grasp_target(hand, centres[hand], 2.0 * cup.radius)
        + (cup.half_height - pour.grip_below_rim - rig.grasp_above_centre_m) * UP
        + pour.grip_behind_m * FORWARD
        for hand, cup in cups.items()
    }
    styles = {hand: Style.draw(rng, rig.hover, rig.reach_error_m, rig.carry_arc) for hand in HANDS}
    moves = Choreography(rig, styles, rng)
    moves.rolls = {hand: TiltPath(INWARD[hand][1] * FORWARD).add(0.0, 0.0) for hand in HANDS}
    for hand in HANDS:
        _pick_up(moves, hand, grasps[hand], styles[hand], pour)
    moves.sync(0.2)
    parked = grasps[source] + pour.lift_m * UP - float(rng.uniform(*pour.park_outward_m)) * INWARD[source]
    moves.add(source, 0.7, parked, False)

    station = np.array([centres[receiver][0], 0.0, centres[receiver][2]])
    station += np.array([rng.uniform(-0.003, 0.003), -rng.uniform(*pour.station_y_m) * INWARD[receiver][1], 0.0])
    station_grasp = grasps[receiver] + (station - centres[receiver])
    moves.carry(receiver, station_grasp + pour.lift_m * UP)
    _set_down(moves, receiver, station_grasp, rig)

    tilt = float(rng.uniform(*pour.tilt))
    roll = geometry.axis_angle_to_matrix(INWARD[source][1] * FORWARD * tilt)
    axis, low_side = roll @ UP, roll @ -INWARD[source]
    rim = station[2] + cups[receiver].half_height
    lip = np.array([station[0], station[1], rim]) + pour.lip_back_m * INWARD[source]
    lip += float(rng.uniform(*pour.lip_above_m)) * UP + rng.uniform(-0.003, 0.003) * FORWARD
    lip += pour.seated_behind_m * FORWARD
    pour_grasp = lip - pour.grip_below_rim * axis - (cups[source].radius - cup_wall(task, cups[source])) * low_side
    clear = rim + 2.0 * cups[source].half_height - pour.grip_below_rim + pour.clearance_m
    above = np.array([*pour_grasp[:2], max(clear, pour_grasp[2])])
    moves.hold(source, max(moves.paths[receiver].end_s - moves.paths[source].end_s, 0.0), False)
    moves.carry(source, above)
    moves.hold(source, styles[source].pause_s, False)
    moves.add(source, pour.tilt_s, pour_grasp, False, tilt)
    moves.hold(source, float(rng.uniform(1.3, 1.6)), False)
    moves.add(source, 0.9, above, False, 0.0)
    moves.carry(source, grasps[source] + pour.lift_m * UP)
    _set_down(moves, source, grasps[source], rig)
    rig.tilts.update(moves.rolls)
    return PathOperator(rig, moves.paths, styles)


def _pick_up(moves: Choreography, hand: str, grasp: np.ndarray, style: Style, pour: RobotPourStyle) -> None:
    """Rise, come over ``grasp`` from above (missing first, then correcting), open, come down, close, lift."""
    rest = moves.paths[hand].positions[-1]
    moves.add(hand, 0.4, rest + moves.rig.rise_first_m * UP, False)
    missed = grasp + np.array([*style.reach_error_m, style.hover_m])
    moves.add(hand, 1.0, missed, False)
    moves.add(hand, 0.35, grasp + style.hover_m * UP, True)
    moves.hold(hand, style.pause_s, True)
    moves.add(hand, 0.6, grasp, True)
    moves.hold(hand, 0.15, True)
    moves.hold(hand, moves.seconds(hand, 0.8), False)
    moves.hold(hand, style.pause_s, False)
    moves.add(hand, 0.6, grasp + pour.lift_m * UP, False)


def _set_down(moves: Choreography, hand: str, grasp: np.ndarray, rig: RobotRig) -> float:
    """Lower the cup onto the bench at ``grasp``, open, rise and go back to rest; the time the hand is clear."""
    style = moves.styles[hand]
    moves.add(hand, 0.6, grasp + 0.003 * UP, False)
    moves.hold(hand, style.pause_s, False)
    moves.hold(hand, moves.seconds(hand, 0.4), True)
    moves.add(hand, 0.5, grasp + 0.06 * UP, True)
    clear_s = moves.paths[hand].end_s
    moves.add(hand, 0.8, rig.rest(hand), False, 0.0)
    return clear_s


def cup_wall(task: Pouring, cup: Item) -> float:
    """The side wall's thickness (m) of ``cup``."""
    return task.cavities[cup.name].wall
