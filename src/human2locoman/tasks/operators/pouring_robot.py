"""LocoMan's scripted pouring demonstrator (kneeling, both grippers), through eq. 1 and the whole-body controller.

The robot's cups are low mugs with a handle at the back (their bodies are wider than the jaws open parallel),
standing at the table's back edge with the handle over it. Both grippers come down from above over the handles,
close on them and lift the mugs; the source's hand moves its mug a little outward. The receiver's hand puts its
mug down on the source's side of the table, near the middle, lets go and rises clear (the two front legs collide
when both grippers are near the middle). Then the operator looks where the receiver and the held source actually
are (:class:`PouringOperator`) and plans the pour (:class:`Pour`): the source is carried over the receiver, high
enough for the legs to pass it, and rolled *outward* about the forward axis through the grasp point (inward the
kneeling robot rolls only ~30 deg, and a ball leaves a cup only past 90 deg) in two stages, just past the
horizontal and then further, so that its low lip lies over the receiver's mouth and the ball rolls out slowly and
drops in. It rolls back, goes back to its spot and is put down.

:class:`RollingRig` turns the XR wrist so that the gripper rolls about a world axis while the grasp point stays
on the path (eq. 1 maps the wrist's rotation relative to its reset onto the gripper's reset orientation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from human2locoman import geometry
from human2locoman.contract import EEF_RPY, HANDS
from human2locoman.errors import ConfigError
from human2locoman.tasks.base import EpisodePlan, Item
from human2locoman.tasks.operators.motion import FORWARD, UP, Choreography, Resting, Style, TiltPath
from human2locoman.tasks.operators.rigs import PathOperator, RobotRig
from human2locoman.tasks.pouring import Pouring

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv

OPEN_GRIP_RAD = 1.0
"""The gripper opens only this far (about 2 cm clear of a handle's side): wider, the swinging jaw sweeps into
the robot's own legs near the middle."""
RISE_M = 0.07
"""Having let go, the gripper rises this much (its open jaw clear of the handle) and goes back to this much above
its rest (where it is clear of the mug, which stands just below the resting gripper)."""
INWARD: dict[str, np.ndarray] = {"right": np.array([0.0, 1.0, 0.0]), "left": np.array([0.0, -1.0, 0.0])}
"""Each hand's inward direction (unit, unified frame)."""


@dataclass(frozen=True)
class RobotPourStyle:
    """How LocoMan holds and pours (m, rad, s).

    It grips a handle ``grip_above_m`` above its centre and lifts the mug by ``lift_m``; the source then moves
    ``park_outward_m`` outward. The receiver is put down ``station_y_m`` (drawn) to the source's side of the
    middle. The source is carried there and back ``travel_above_m`` higher than where it comes ``clearance_m``
    over the receiver's rim, rolled outward to each of ``tilts`` (drawn) over ``tilt_s`` and held ``hold_s``
    (drawn), its low lip ``lip_above_m`` (drawn) over the receiver's rim and ``lip_inward_m`` inward of the
    receiver's axis (the ball keeps going outward as it falls). The episode lasts ``spare_s`` longer than the
    nominal plan."""

    grip_above_m: float = 0.001
    lift_m: float = 0.065
    station_y_m: tuple[float, float] = (0.07, 0.08)
    clearance_m: float = 0.02
    travel_above_m: float = 0.04
    tilts: tuple[tuple[float, float], ...] = ((1.6, 1.65), (1.8, 1.9))
    tilt_s: tuple[float, ...] = (2.5, 1.2)
    lip_above_m: tuple[float, float] = (0.015, 0.02)
    lip_inward_m: float = 0.012
    hold_s: tuple[float, float] = (0.8, 1.0)
    spare_s: float = 1.0
    park_outward_m: float = 0.025


ROBOT_POUR = RobotPourStyle()


class RollingRig(RobotRig):
    """:class:`RobotRig` whose grippers also roll by their :class:`TiltPath` (``tilts[hand]``; none: no roll),
    a world-axis rotation of the gripper about its grasp point."""

    def __init__(self, env: H2LEnv) -> None:
        super().__init__(env)
        self.tilts: dict[str, TiltPath] = {}
        self._reset_rotations: dict[str, np.ndarray] = {
            hand: geometry.rpy_to_matrix(self._p0[EEF_RPY[hand]]) for hand in HANDS
        }

    def wrist(self, hand: str, grasp_point: np.ndarray, t: float) -> np.ndarray:
        pose = super().wrist(hand, grasp_point, t)
        if hand not in self.tilts:
            return pose
        reset = self._reset_rotations[hand]
        return geometry.make_pose(reset.T @ self.tilts[hand].rotation(t) @ reset, pose[:3, 3])

    def pinch(self, grip_open: bool) -> float:
        return self.mapping.pinch.tip_distance(OPEN_GRIP_RAD) if grip_open else super().pinch(False)


def robot_pouring_operator(task: Pouring, plan: EpisodePlan, env: H2LEnv) -> PouringOperator:
    """LocoMan's demonstrator of ``plan`` in ``env`` (after ``env.reset`` with the plan's object poses)."""
    cups: dict[str, Item] = {hand: plan.targets[hand] for hand in HANDS}
    missing = [cup.name for cup in cups.values() if cup.name not in task.handles]
    if missing:
        raise ConfigError(f"LocoMan pours only from cups with a handle (its jaws close on it), not {missing}")
    rng = np.random.default_rng([plan.seed, 0x9048])
    pour = ROBOT_POUR
    source = next(hand for hand, cup in cups.items() if cup.name == plan.targets["source"].name)
    receiver = "left" if source == "right" else "right"
    centres = {hand: np.asarray(env.object_pose(cup.name)[:3]) for hand, cup in cups.items()}
    rig = RollingRig(env)
    handles = {
        hand: geometry.rot_z(float(env.object_pose(cup.name)[5])) @ np.asarray(task.handles[cup.name].pos)
        for hand, cup in cups.items()
    }
    grasps = {
        hand: rig.grasp_target(hand, centres[hand] + handles[hand], 2.0 * task.handles[cup.name].size[1])
        + (pour.grip_above_m - rig.grasp_above_centre_m) * UP
        for hand, cup in cups.items()
    }
    styles: dict[str, Style] = {hand: Style.draw(rng, rig.hover, rig.reach_error_m, rig.carry_arc) for hand in HANDS}
    moves = Choreography(rig, styles, rng, {hand: INWARD[hand][1] * FORWARD for hand in HANDS})
    for hand in HANDS:
        _pick_up(moves, hand, grasps[hand], styles[hand], pour)
    moves.sync(0.2)
    moves.add(source, 0.6, moves.paths[source].positions[-1] - pour.park_outward_m * INWARD[source], False)

    station = np.array([centres[receiver][0], 0.0, centres[receiver][2]])
    station += np.array([rng.uniform(-0.002, 0.002), float(rng.uniform(*pour.station_y_m)) * -INWARD[source][1], 0.0])
    station_grasp = grasps[receiver] + (station - centres[receiver])
    moves.carry(receiver, station_grasp + pour.lift_m * UP)
    clear_s = _set_down(moves, receiver, station_grasp, rig)
    moves.hold(source, max(clear_s - moves.paths[source].end_s, 0.0), False)
    pouring = Pour(
        moves, source, cups[source], cups[receiver], grasps[source], centres[source] - grasps[source], pour, rng
    )
    operator = PouringOperator(rig, moves, pouring, env, replan_s=moves.paths[source].end_s)
    pouring.append(station, centres[source] - grasps[source])  # the nominal pour, for the episode's length
    operator.duration_s = max(path.end_s for path in moves.paths.values()) + pour.spare_s
    rig.tilts.update(moves.rolls)
    return operator


@dataclass
class Pour:
    """The source hand's part from its cup lifted at its spot (``grasp``, cup centre ``centre_from_grasp`` from
    it) to that cup put back down: carry it over the receiver, roll it outward in stages, roll back, put it down.
    :meth:`append` keyframes it for a receiver standing at ``station`` (its centre), the cup held with its centre
    ``held_from_grasp`` from the grasp point (as planned, or as the simulator shows it)."""

    moves: Choreography
    hand: str
    cup: Item
    receiver: Item
    grasp: np.ndarray
    centre_from_grasp: np.ndarray
    style: RobotPourStyle
    rng: np.random.Generator

    def __post_init__(self) -> None:
        self.lip_above = float(self.rng.uniform(*self.style.lip_above_m))
        self.lip_forward = float(self.rng.uniform(-0.003, 0.003))
        self.tilts = [float(self.rng.uniform(*tilt)) for tilt in self.style.tilts]
        self.holds = [float(self.rng.uniform(*self.style.hold_s)) for _ in self.style.tilts]

    def append(self, station: np.ndarray, held_from_grasp: np.ndarray) -> None:
        moves, hand, pour, inward = self.moves, self.hand, self.style, INWARD[self.hand]
        rim = station[2] + self.receiver.half_height
        lip = np.array([station[0], station[1], rim]) + pour.lip_inward_m * inward
        lip += self.lip_above * UP + self.lip_forward * FORWARD
        lip_from_grasp = held_from_grasp + self.cup.half_height * UP - self.cup.radius * inward
        rolls = [geometry.axis_angle_to_matrix(inward[1] * FORWARD * tilt) for tilt in self.tilts]
        pour_grasps = [lip - roll @ lip_from_grasp for roll in rolls]
        clear = rim + pour.clearance_m - held_from_grasp[2] + self.cup.half_height
        above = np.array([*pour_grasps[0][:2], max(clear, pour_grasps[0][2])])
        travel = above[2] + pour.travel_above_m
        moves.add(hand, 0.6, np.array([*moves.paths[hand].positions[-1][:2], travel]), False)
        moves.add(hand, 1.0, np.array([*above[:2], travel]), False)
        moves.add(hand, 0.5, above, False)
        moves.hold(hand, moves.styles[hand].pause_s, False)
        for tilt, pour_grasp, tilt_s, hold_s in zip(self.tilts, pour_grasps, pour.tilt_s, self.holds, strict=True):
            moves.add(hand, tilt_s, pour_grasp, False, tilt)
            moves.hold(hand, hold_s, False)
        moves.add(hand, 0.9, above, False, 0.0)
        moves.add(hand, 0.5, np.array([*above[:2], travel]), False)
        moves.add(hand, 1.0, np.array([*self.grasp[:2], travel]), False)
        moves.add(hand, 0.6, self.grasp + pour.lift_m * UP, False)
        _set_down(moves, hand, self.grasp, moves.rig)


class PouringOperator(PathOperator):
    """:class:`PathOperator` that, once the receiver stands on the table (at ``replan_s``), looks where it and the
    held source cup actually are (as the shoe-rack operator looks at its shoes) and plans the pour from there."""

    def __init__(self, rig: RollingRig, moves: Choreography, pour: Pour, env: H2LEnv, replan_s: float) -> None:
        super().__init__(rig, moves.paths, moves.styles)
        self.moves, self.pour, self.env, self.replan_s = moves, pour, env, replan_s
        self._keyframes = (len(moves.paths[pour.hand].times), len(moves.rolls[pour.hand].times))
        self._replanned = False

    def wrist_pose(self, hand: str, t: float) -> np.ndarray:
        if not self._replanned and t >= self.replan_s:
            self._replan()
        return super().wrist_pose(hand, t)

    def _replan(self) -> None:
        self._replanned = True
        hand, (path_count, roll_count) = self.pour.hand, self._keyframes
        path, roll = self.moves.paths[hand], self.moves.rolls[hand]
        for keyframes in (path.times, path.positions, path.grips):
            del keyframes[path_count:]
        del roll.times[roll_count:], roll.angles[roll_count:]
        station = np.asarray(self.env.object_pose(self.pour.receiver.name)[:3])
        held = np.asarray(self.env.object_pose(self.pour.cup.name)[:3]) - path.positions[-1]
        self.pour.append(station, held)


def _pick_up(moves: Choreography, hand: str, grasp: np.ndarray, style: Style, pour: RobotPourStyle) -> None:
    """Come over ``grasp`` from above (missing first, then correcting), open, come down, close, lift."""
    missed = grasp + np.array([*style.reach_error_m, style.hover_m])
    moves.add(hand, 1.0, missed, False)
    moves.add(hand, 0.35, grasp + style.hover_m * UP, True)
    moves.hold(hand, style.pause_s, True)
    moves.add(hand, 0.6, grasp, True)
    moves.hold(hand, 0.15, True)
    moves.hold(hand, moves.seconds(hand, 0.8), False)
    moves.hold(hand, style.pause_s, False)
    moves.add(hand, 0.6, grasp + pour.lift_m * UP, False)


def _set_down(moves: Choreography, hand: str, grasp: np.ndarray, rig: Resting) -> float:
    """Lower the mug onto the table at ``grasp``, open, rise and go back to rest; the time the hand is clear."""
    style = moves.styles[hand]
    moves.add(hand, 0.6, grasp + 0.003 * UP, False)
    moves.hold(hand, style.pause_s, False)
    moves.hold(hand, moves.seconds(hand, 0.4), True)
    moves.add(hand, 0.6, grasp + RISE_M * UP, True)
    clear_s = moves.paths[hand].end_s
    moves.add(hand, 0.8, rig.rest(hand) + RISE_M * UP, True, 0.0)
    moves.hold(hand, 0.3, False)
    return clear_s
