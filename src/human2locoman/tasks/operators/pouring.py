"""The scripted pouring demonstrator: both hands pick up their cups, the receiver is set down in the middle,
the source hand rolls its cup over it so the ball falls in, and puts it back where it was; both let go.

A human pinch (thumb and index) holds a cup well against turning about any axis but the pinch line, and
gripped from above its palm and fingers lie over the mouth. So each hand holds its cup from the side: the
wrist rolls a quarter turn while reaching (palm facing the cup from outside, the pinch across the diameter
along x) and the source pours by rolling back past palm-down, the mouth turning towards the receiver while
the palm ends up over the cup's body, clear of the ball's way out. The cup's weight then hardly twists the
pinch: its centre of mass lies close to the pinch line. The receiver stands on the table while the ball
falls in (a hand over it would be in the ball's way), which keeps every substep of the paper's task:
both cups are picked up, the ball poured, both put down.

A wrist's roll is a :class:`TiltPath` kept in step with its :class:`HandPath` (:class:`Choreography`);
:class:`HumanPourRig` turns the wrist about the grasp point, so the fingertips stay where the path puts them.
Each hand draws its own :class:`Style` from the episode seed (speed, pauses, reach error corrected before
closing in, carry arcs, tremor); the station, the pour's height and the tilt are drawn too.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from human2locoman import geometry
from human2locoman.contract import HANDS
from human2locoman.tasks.base import EpisodePlan, Item
from human2locoman.tasks.operators.motion import FORWARD, UP, Choreography, Style, TiltPath
from human2locoman.tasks.operators.rigs import HumanRig, PathOperator
from human2locoman.tasks.pouring import Pouring

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv


class HumanPourRig(HumanRig):
    """:class:`HumanRig` whose wrists also roll by their :class:`TiltPath` (``tilts[hand]``, none: no roll)
    about the grasp point."""

    def __init__(self, env: H2LEnv, pinches: Mapping[str, tuple[float, float]]) -> None:
        super().__init__(env, pinches)
        self.tilts: dict[str, TiltPath] = {}

    def wrist(self, hand: str, grasp_point: np.ndarray, t: float) -> np.ndarray:
        pose = super().wrist(hand, grasp_point, t)
        tilt = self.tilts[hand].rotation(t) if hand in self.tilts else np.eye(3)
        return geometry.make_pose(tilt @ pose[:3, :3], grasp_point + tilt @ (pose[:3, 3] - grasp_point))


SIDE_ROLL = np.pi / 2.0
"""The wrist's roll (rad) while holding a cup from the side."""


@dataclass(frozen=True)
class PourStyle:
    """How one embodiment holds and pours (m, rad, s).

    A hand holds its cup from the side: its wrist rolls a quarter turn while it reaches (palm towards the cup,
    on the hand's outer side) and comes in from ``approach_m`` outwards to pinch across the diameter
    ``grip_below_rim`` under the rim; it lifts the cup by ``lift_m``. The receiver is set down at its station,
    ``station_forward_m`` in front of the cups' mean position and ``station_inward`` of the way from its own spot
    to the middle, and let go. The source's grasp point then comes to ``pour_height_m`` above the receiver's rim
    and ``pour_side_m`` to the source's side of its axis, from ``approach_m`` further out and ``clearance_m``
    higher, while the wrist rolls the mouth towards the receiver by ``tilt`` in ``tilt_s``; it rolls back out the
    same way. On a low cup (:meth:`grip_height`, :meth:`held_roll`, :meth:`roll_seconds`) the pinch is higher up
    and the wrist rolls less, and faster."""

    grip_below_rim: float
    approach_m: tuple[float, float]
    lift_m: float
    station_forward_m: float
    station_inward: float
    pour_height_m: tuple[float, float]
    pour_side_m: float
    clearance_m: float
    tilt: tuple[float, float]
    tilt_s: float
    grip_above_base_m: float
    grip_below_rim_min_m: float
    low_cup_m: float
    low_cup_roll: float
    low_cup_tilt_s: float

    def grip_height(self, cup: Item) -> float:
        """Height (m) of the pinch over the centre of ``cup``: ``grip_below_rim`` under the rim, but on a low cup
        no lower than ``grip_above_base_m`` over its base (the fingers below the pinch would meet the table) and
        at least ``grip_below_rim_min_m`` under the rim."""
        height = 2.0 * cup.half_height
        above_base = max(height - self.grip_below_rim, min(self.grip_above_base_m, height - self.grip_below_rim_min_m))
        return above_base - cup.half_height

    def held_roll(self, cup: Item) -> float:
        """The wrist's roll (rad) while holding ``cup``: a quarter turn, less on a low cup (the fingers below the
        pinch then reach out over the table rather than under the cup's base)."""
        return SIDE_ROLL if 2.0 * cup.half_height >= self.low_cup_m else self.low_cup_roll

    def roll_seconds(self, cup: Item) -> float:
        """The time (s, at a speed of 1) the wrist takes to roll source ``cup`` into the pour: ``tilt_s``, on a low
        cup ``low_cup_tilt_s``. Rolled in 1.2 s like a low cup, a tall one (the ball rolls its whole length)
        poured on 248 of 267 seeds in 0-399 (AMD EPYC), 96 of 106 into a low mug: on the five seeds traced the
        ball left the cup 0.13-0.29 m/s forward and hopped the mug's far rim. Rolled in 2 s: 266 of 267, 106 of
        106 into mugs. Low sources rolled in 2 s succeeded less often (64 of 74 seeds in 0-199, against 69)."""
        return self.tilt_s if 2.0 * cup.half_height >= self.low_cup_m else self.low_cup_tilt_s


HUMAN_POUR = PourStyle(
    grip_below_rim=0.015,
    approach_m=(0.06, 0.08),
    lift_m=0.06,
    station_forward_m=0.02,
    station_inward=0.6,
    pour_height_m=(0.055, 0.065),
    pour_side_m=0.02,
    clearance_m=0.02,
    tilt=(1.85, 2.0),
    tilt_s=2.0,
    grip_above_base_m=0.036,
    grip_below_rim_min_m=0.01,
    low_cup_m=0.06,
    low_cup_roll=np.pi / 4.0,
    low_cup_tilt_s=1.2,
)
OUTWARD = {"right": np.array([0.0, -1.0, 0.0]), "left": np.array([0.0, 1.0, 0.0])}
"""Each hand's side (unit, unified frame)."""
BACK_OUT_RISE = 0.5
"""Having let go, the hand backs out this much up per unit outward (its fingers leave the rim before the body)."""


def _pick_up(moves: Choreography, hand: str, grasp: np.ndarray, pour: PourStyle, roll: float = SIDE_ROLL) -> None:
    """Reach beside ``grasp`` rolling the wrist (missing first, then correcting), come in open, close, lift."""
    style, out = moves.styles[hand], OUTWARD[hand]
    away = float(moves.rng.uniform(*pour.approach_m))
    missed = grasp + away * out + np.array([style.reach_error_m[0], 0.0, abs(style.reach_error_m[1])])
    moves.add(hand, 1.0, missed, True, roll)
    moves.add(hand, 0.35, grasp + away * out, True)
    moves.hold(hand, style.pause_s)
    moves.add(hand, 0.6, grasp, True)
    moves.hold(hand, 0.15)
    moves.hold(hand, moves.seconds(hand, 0.7), False)
    moves.hold(hand, style.pause_s, False)
    moves.add(hand, 0.6, grasp + pour.lift_m * UP, False)


def _set_down(moves: Choreography, hand: str, grasp: np.ndarray, pour: PourStyle, roll: float = SIDE_ROLL) -> float:
    """Lower the cup from ``lift_m`` above ``grasp`` onto the table, let go, back out and go back to rest
    (a wrist rolled by ``roll``, less than a quarter turn, unrolls while backing out); the time at which the
    hand is clear of the cup."""
    style = moves.styles[hand]
    out = OUTWARD[hand] + BACK_OUT_RISE * UP
    moves.add(hand, 0.6, grasp + 0.003 * UP, False)
    moves.hold(hand, style.pause_s, False)
    moves.hold(hand, moves.seconds(hand, 0.3), True)
    moves.hold(hand, 0.2, True)
    moves.add(hand, 0.5, grasp + pour.approach_m[0] * out, True, max(roll, SIDE_ROLL))
    moves.add(hand, 0.4, grasp + pour.approach_m[0] * out + pour.lift_m * UP, True)
    clear_s = moves.paths[hand].end_s
    moves.add(hand, 0.7, moves.rig.rest(hand), True, 0.0)
    return clear_s


def pouring_operator(task: Pouring, plan: EpisodePlan, env: H2LEnv) -> PathOperator:
    """The human's demonstrator of ``plan`` in ``env`` (after ``env.reset`` with the plan's object poses)."""
    rng = np.random.default_rng([plan.seed, 0x9047])
    cups: dict[str, Item] = {hand: plan.targets[hand] for hand in HANDS}
    source = next(hand for hand, cup in cups.items() if cup.name == plan.targets["source"].name)
    receiver = "left" if source == "right" else "right"
    pour = HUMAN_POUR
    centres = {hand: np.asarray(env.object_pose(cup.name)[:3]) for hand, cup in cups.items()}
    grasps = {hand: centres[hand] + pour.grip_height(cup) * UP for hand, cup in cups.items()}
    rig = HumanPourRig(env, {hand: (0.0, 2.0 * cup.radius) for hand, cup in cups.items()})
    styles = {hand: Style.draw(rng, rig.hover, rig.reach_error_m, rig.carry_arc) for hand in cups}
    moves = Choreography(rig, styles, rng, {hand: -OUTWARD[hand][1] * FORWARD for hand in styles})
    rolls = {hand: pour.held_roll(cup) for hand, cup in cups.items()}
    for hand in cups:
        _pick_up(moves, hand, grasps[hand], pour, rolls[hand])
    moves.sync(0.2)

    middle = 0.5 * (centres["right"] + centres["left"])
    station = centres[receiver] + pour.station_inward * (middle - centres[receiver])
    station += np.array([pour.station_forward_m + rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01), 0.0])
    station_grasp = station + (grasps[receiver] - centres[receiver])
    moves.carry(receiver, station_grasp + pour.lift_m * UP)
    clear_s = _set_down(moves, receiver, station_grasp, pour, rolls[receiver])

    rim = station[2] + cups[receiver].half_height
    pivot = np.array([station[0], station[1], rim]) + pour.pour_side_m * OUTWARD[source]
    pivot += rng.uniform(*pour.pour_height_m) * UP + rng.uniform(-0.004, 0.004) * FORWARD
    below_grasp = grasps[source][2] - centres[source][2] + cups[source].half_height
    beside = pivot + pour.approach_m[1] * OUTWARD[source]
    beside[2] = max(pivot[2], rim + pour.clearance_m + below_grasp)
    moves.hold(source, max(clear_s - moves.paths[source].end_s, 0.0), False)
    moves.carry(source, beside)
    moves.hold(source, styles[source].pause_s, False)
    tilt = float(rng.uniform(*pour.tilt))
    moves.add(source, pour.roll_seconds(cups[source]), pivot, False, rolls[source] - tilt)
    moves.hold(source, float(rng.uniform(0.6, 0.9)), False)
    moves.add(source, 0.9, beside, False, rolls[source])
    moves.carry(source, grasps[source] + pour.lift_m * UP, over_m=0.02)
    _set_down(moves, source, grasps[source], pour, rolls[source])
    rig.tilts.update(moves.rolls)
    return PathOperator(rig, moves.paths, styles)
