"""The scripted shoe-rack demonstrator: taps shoes into line, looking at each shoe before every tap.

Pushing is not open-loop repeatable (a shoe turns and slides as it is pushed), so the operator works
like a person: it looks at the shoe before each tap. While the shoe sticks out it pushes the toe's centre
in by a little less than the error; while it is turned it taps the side of the toe; once it is in line the
hand moves on (unimanual: backs out and down to the lower level, the second shoe) and finally back to
rest. The pinch stays closed (the index and thumb pads are the human's colliding fingertips). Every
episode draws a :class:`Style` (speed, pauses, tremor) and per-tap jitter from its seed; the simulation
is deterministic, so the same seed gives the same episode.

LocoMan (:class:`PokingOperator`, through eq. 1 and the whole-body controller) works with its closed,
forward-pointing gripper: it leans in and turns its torso toward each tap (:class:`LeaningRig`, the head
moves), taps the side of the toe while a turned shoe still sticks out of the rack (the gripper does not
reach deep inside), then pokes the toe in, on its protruding half for the last few degrees.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from human2locoman import geometry
from human2locoman.tasks.base import EpisodePlan, Item, body_position
from human2locoman.tasks.operators.motion import HandPath, Style
from human2locoman.tasks.operators.rigs import LEAN_M, HumanRig, LeaningRig, PathOperator
from human2locoman.tasks.shoe_rack import ShoeRack, body_yaw, footprint_extents

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv

STANDOFF_M = 0.035
"""How far in front of the contact point a tap starts and ends."""
FRONT_REACH_M = 0.032
"""How far ahead of the pinch point (that the paths steer) a forward tap acts: the closed index pad (the
human's colliding fingertip) plus the shoe's slide after contact; calibrated on the bundled human model."""
TAP_GAIN = 0.7
"""Fraction of the remaining error a tap corrects (the rest is left to the next tap, never overshooting)."""
CORNER_FRACTION = 0.7
"""Where along the shoe a side tap lands (fraction of the half length from the centre, towards the toe)."""
SIDE_REACH_M = 0.006
"""The fingertips' reach beside the pinch point when tapping sideways."""
SIDE_EXTRA_M = 0.004
"""A side tap goes this much beyond the geometric correction (the shoe's friction takes it), and this much
more after each side tap that hardly turned the shoe."""
HOVER_M = 0.04
"""Between taps the fingertips pass this high over the shoe's top."""
FRONT_CLEARANCE_M = 0.12
"""Before a shoe's first tap the hand backs out to this far in front of the rack, then moves over to it."""
MAX_PUSH_M = 0.04
"""The longest single forward tap (a long shove slides the shoe past its line)."""
TAPS_PER_SHOE = 6
TAP_S = 2.8
"""The episode lasts ``TAPS_PER_SHOE`` taps of ``TAP_S`` (s, at speed 1) per shoe; a shoe still out of line
then is a failed demonstration."""


@dataclass(frozen=True)
class Job:
    """Bring ``shoe`` in line: its centre at world x ``line_x`` (or, with ``partner``, its toe level with the
    partner's), yaw ``0`` (or the partner's)."""

    shoe: Item
    line_x: float
    partner: Item | None = None


class TappingOperator(PathOperator):
    """A :class:`PathOperator` whose one hand's path grows a tap at a time from the simulator's state."""

    def __init__(self, rig: Any, env: H2LEnv, task: ShoeRack, hand: str, jobs: list[Job], style: Style, seed: int):
        self.env, self.task, self.hand, self.jobs = env, task, hand, list(jobs)
        self.rng = np.random.default_rng([seed, 0x5E0])
        self.to_unified = geometry.pose_inverse(env.agent.unified_frame)
        self._last_shoe: Item | None = None
        self._last_turn: float | None = None
        self._side_extra = SIDE_EXTRA_M
        super().__init__(rig, {hand: HandPath().add(0.0, rig.rest(hand), False)}, {hand: style})
        self.duration_s = (1.5 + len(jobs) * TAPS_PER_SHOE * TAP_S) / style.speed

    def wrist_pose(self, hand: Any, t: float) -> np.ndarray:
        path = self.paths.get(hand)
        while path is not None and t >= path.end_s and self.jobs:
            self._plan_next(path)
        return super().wrist_pose(hand, t)

    def _seconds(self, base: float) -> float:
        return base * float(self.rng.uniform(0.85, 1.15)) / self.styles[self.hand].speed

    def _unified(self, point: np.ndarray) -> np.ndarray:
        return geometry.transform_points(self.to_unified, np.asarray(point, dtype=np.float64)[None])[0]

    def _plan_next(self, path: HandPath) -> None:
        job = self.jobs[0]
        tap = self._next_tap(job)
        if tap is None:
            self.jobs.pop(0)
            self._last_turn, self._side_extra = None, SIDE_EXTRA_M
            if not self.jobs:
                up = path.positions[-1] + self._unified_offset([0.0, 0.0, 0.04])
                path.add(self._seconds(0.4), up, False).add(self._seconds(0.8), self.rig.rest(self.hand), False)
            return
        contact, direction, push, reach = tap
        along = np.array([*direction, 0.0])
        start = contact - (reach + STANDOFF_M) * along
        above = start + np.array([0.0, 0.0, job.shoe.size[2] + HOVER_M])
        if len(path.positions) == 1 or job.shoe != self._last_shoe:
            here = geometry.transform_points(self.env.agent.unified_frame, path.positions[-1][None])[0]
            clear_x = self.task.rack.front_x - FRONT_CLEARANCE_M
            path.add(self._seconds(0.5), self._unified(np.array([min(here[0], clear_x), here[1], here[2]])), False)
            path.add(self._seconds(0.7), self._unified(np.array([clear_x, start[1], above[2]])), False)
        else:
            path.add(
                self._seconds(0.3),
                path.positions[-1] + self._unified_offset([0.0, 0.0, job.shoe.size[2] + HOVER_M]),
                False,
            )
        self._last_shoe = job.shoe
        path.add(self._seconds(0.4), self._unified(above), False)
        path.add(self._seconds(0.3), self._unified(start), False).hold(self.styles[self.hand].pause_s * 0.5)
        end = contact + (push - reach) * along
        path.add(self._seconds(0.9), self._unified(end), False).hold(0.15)
        path.add(self._seconds(0.3), self._unified(end - STANDOFF_M * along), False)

    def _unified_offset(self, offset: list[float]) -> np.ndarray:
        return np.asarray(self.to_unified[:3, :3] @ np.asarray(offset, dtype=np.float64))

    def _target(self, job: Job) -> tuple[float, float]:
        """World x of the shoe's centre and its yaw (rad) when it is in line: on its line, or level with its
        partner's toe and as turned as the partner."""
        if job.partner is None:
            return job.line_x, 0.0
        partner = job.partner
        return (
            float(body_position(self.env, partner.name)[0] - partner.size[0] + job.shoe.size[0]),
            body_yaw(self.env, partner.name),
        )

    def _next_tap(self, job: Job) -> tuple[np.ndarray, np.ndarray, float, float] | None:
        """The next tap: world contact point ``(3,)``, push direction ``(2,)``, push distance and the hand's
        reach ahead of its pinch point in that direction (m); None when the shoe is in line. While it sticks
        out the toe's centre is pushed in; then a turned shoe is tapped on the side of its toe."""
        shoe, alignment = job.shoe, self.task.alignment
        centre, yaw = body_position(self.env, shoe.name), body_yaw(self.env, shoe.name)
        target_x, target_yaw = self._target(job)
        turn = float(geometry.wrap_angle(yaw - target_yaw))
        out = target_x - centre[0]
        hx, hy = shoe.size[0], shoe.size[1]
        rotation = geometry.rot_z(yaw)[:2, :2]
        jitter = float(self.rng.uniform(-0.15, 0.15))
        if out > 0.5 * alignment.distance:
            local, direction = np.array([-hx, jitter * hy]), np.array([1.0, 0.0])
            push, reach = min(TAP_GAIN * out, MAX_PUSH_M), FRONT_REACH_M
        elif abs(turn) > 0.5 * alignment.yaw:
            side = float(np.sign(turn))
            local = np.array([-(CORNER_FRACTION + 0.2 * jitter) * hx, -side * hy])
            direction = rotation @ np.array([0.0, side])
            if self._last_turn is not None and abs(turn) > 0.8 * abs(self._last_turn):
                self._side_extra += SIDE_EXTRA_M  # the last tap hardly turned it: tap harder
            self._last_turn = turn
            push, reach = -local[0] * abs(np.sin(turn)) + self._side_extra, SIDE_REACH_M
        else:
            return None
        toe = rotation @ local
        return np.array([centre[0] + toe[0], centre[1] + toe[1], centre[2]]), direction, float(push), reach


TORSO_YAW_PER_M = 2.0
TORSO_YAW_FROM_Y = -0.24
TORSO_YAW_MAX = 0.25
"""LocoMan: before each tap the operator turns its torso inward by ``TORSO_YAW_PER_M`` rad per metre that the tap lies
inward of ``TORSO_YAW_FROM_Y`` (the right hand's; mirrored for the left), at most ``TORSO_YAW_MAX`` (rad):
the three-legged robot's gripper reaches the inner part of the rack only with its torso turned, the outer
part only without."""
TORSO_YAW_JITTER = 0.03
"""Each episode's operator turns up to this much (rad) more or less."""
GRIPPER_GEOMS = ("palm", "fixed_pad", "moving_pad")
ROBOT_STANDOFF_M = 0.03
"""LocoMan: a poke or a side tap starts and ends this far from its contact."""
ROBOT_CLEARANCE_M = 0.03
"""LocoMan: between taps the gripper waits this far in front of the shoe's toe (x)."""
SHELF_CLEARANCE_M = 0.008
"""LocoMan: the gripper's lowest point passes this high above the shelf."""
SIDE_TAP_ABOVE = 0.14
"""LocoMan: a shoe turned more than this (rad), or already in, is tapped on the side of its toe (as far in as
the gripper reaches); a shoe less turned that still sticks out is poked on the protruding half of its toe,
which pushes it in and turns it."""
SIDE_TAP_DEPTH_M = 0.03
"""How far behind the rack's front edge a side tap may land (the gripper reaches no further in)."""
POKE_ABOVE = 0.3
"""LocoMan pokes a shoe only while it sticks out more than this fraction of ``align_distance`` (a poke cannot
pull it back); a shoe in that far and still turned gets side taps."""
DONE_FRACTION = 0.6
"""A shoe within this fraction of the alignment tolerances is in line for the robot operator."""
ROBOT_TAPS = 8
"""LocoMan moves on after this many taps of one shoe (the demonstration then fails unless it is in line)."""
SIDE_CONTACT_M = 0.015
"""A side tap lands this far behind the gripper's tip."""
CORNER_TURN = 0.12
"""A poke lands on the toe's protruding corner (80 % of the half width out) for a turn of this much (rad) or
more, proportionally nearer the middle for less."""
CORNER_GAIN = 1.2
"""A corner poke goes this many times the corner's lead (its x ahead of the toe's middle) further in."""


def gripper_extent(env: H2LEnv, hand: str) -> tuple[np.ndarray, np.ndarray]:
    """``(lo (3,), hi (3,))`` the world-axis box around the closed gripper's collision geoms, relative to the
    hand's grasp point (the eef site), as the gripper is held now."""
    model, data = env.model, env.data
    site = data.site_xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{hand}_eef")]
    corners = []
    for name in GRIPPER_GEOMS:
        geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{hand}_{name}")
        half = np.abs(data.geom_xmat[geom].reshape(3, 3)) @ model.geom_size[geom]
        corners += [data.geom_xpos[geom] - half - site, data.geom_xpos[geom] + half - site]
    return np.min(corners, axis=0), np.max(corners, axis=0)


class PokingOperator(TappingOperator):
    """LocoMan's shoe-rack demonstrator: the closed gripper, pointing forward, pokes the toe or taps the side
    of the toe, looking at the shoe before every tap; between taps it waits in front of the toe."""

    def __init__(
        self, rig: LeaningRig, env: H2LEnv, task: ShoeRack, hand: str, jobs: list[Job], style: Style, seed: int
    ) -> None:
        super().__init__(rig, env, task, hand, jobs, style, seed)
        self.leaning = rig
        self.lo, self.hi = gripper_extent(env, hand)
        self.yaw_jitter = float(self.rng.uniform(-TORSO_YAW_JITTER, TORSO_YAW_JITTER))
        self._taps = 0

    def _plan_next(self, path: HandPath) -> None:
        job = self.jobs[0]
        here = geometry.transform_points(self.env.agent.unified_frame, path.positions[-1][None])[0]
        tap = self._next_poke(job)
        if tap is None:
            self.jobs.pop(0)
            self._last_turn, self._side_extra = None, SIDE_EXTRA_M
            if not self.jobs:
                away = np.array([self.task.rack.front_x - FRONT_CLEARANCE_M - self.hi[0], here[1], here[2]])
                path.add(self._seconds(0.6), self._unified(away), False)
                path.add(self._seconds(0.8), self.rig.rest(self.hand), False)
            return
        start, end = tap
        wait_x = min(self._toe_x(job.shoe) - ROBOT_CLEARANCE_M - self.hi[0], start[0])
        self.leaning.turn(self._torso_yaw(start[1]), path.end_s)
        if job.shoe != self._last_shoe:
            clear_x = min(here[0], self.task.rack.front_x - FRONT_CLEARANCE_M - self.hi[0], wait_x)
            path.add(self._seconds(0.5), self._unified(np.array([clear_x, here[1], here[2]])), False)
            path.add(self._seconds(0.7), self._unified(np.array([clear_x, start[1], start[2]])), False)
        else:
            path.add(self._seconds(0.3), self._unified(np.array([wait_x, here[1], start[2]])), False)
        self._last_shoe = job.shoe
        path.add(self._seconds(0.4), self._unified(np.array([wait_x, start[1], start[2]])), False)
        path.add(self._seconds(0.3), self._unified(start), False).hold(self.styles[self.hand].pause_s * 0.5)
        path.add(self._seconds(0.8), self._unified(end), False).hold(0.15)
        path.add(self._seconds(0.3), self._unified(start + 0.5 * (start - end) * [1.0, 1.0, 0.0]), False)

    def _torso_yaw(self, y: float) -> float:
        """The torso's yaw (rad) for a tap at world lateral position ``y``."""
        inward = -1.0 if self.hand == "left" else 1.0
        yaw = TORSO_YAW_PER_M * (inward * y - TORSO_YAW_FROM_Y) + self.yaw_jitter
        return inward * float(np.clip(yaw, 0.0, TORSO_YAW_MAX))

    def _toe_x(self, shoe: Item) -> float:
        """World x of the shoe's footprint corner nearest the robot."""
        centre, yaw = body_position(self.env, shoe.name), body_yaw(self.env, shoe.name)
        return float(centre[0] - footprint_extents(shoe, yaw)[0])

    def _next_poke(self, job: Job) -> tuple[np.ndarray, np.ndarray] | None:
        """The next tap as world grasp points ``(3,)`` where it starts and where it ends; None when the shoe is
        in line (or has had its ``ROBOT_TAPS`` taps)."""
        shoe, alignment, lo, hi = job.shoe, self.task.alignment, self.lo, self.hi
        centre, yaw = body_position(self.env, shoe.name), body_yaw(self.env, shoe.name)
        target_x, target_yaw = self._target(job)
        turn, out = float(geometry.wrap_angle(yaw - target_yaw)), target_x - centre[0]
        self._taps = self._taps + 1 if job.shoe == self._last_shoe else 1
        if self._taps > ROBOT_TAPS or (
            abs(out) <= DONE_FRACTION * alignment.distance and abs(turn) <= DONE_FRACTION * alignment.yaw
        ):
            return None
        hx, hy = shoe.size[0], shoe.size[1]
        rotation = geometry.rot_z(yaw)[:2, :2]
        z = centre[2] - shoe.half_height + SHELF_CLEARANCE_M - lo[2]
        jitter = float(self.rng.uniform(-0.05, 0.05))
        if abs(turn) > SIDE_TAP_ABOVE or out <= POKE_ABOVE * alignment.distance:
            side = float(np.sign(turn))
            along = min(0.85 + jitter, (self.task.rack.front_x + SIDE_TAP_DEPTH_M - centre[0]) / (hx * np.cos(turn)))
            along = float(np.clip(along, 0.6, 0.95))
            flank = centre[:2] + rotation @ np.array([-along * hx, -side * hy])
            if self._last_turn is not None and abs(turn) > 0.8 * abs(self._last_turn):
                self._side_extra += SIDE_EXTRA_M
            self._last_turn = turn
            push = along * hx * abs(np.sin(turn)) + self._side_extra
            face = hi[1] if side > 0 else lo[1]
            start = np.array([flank[0] - hi[0] + SIDE_CONTACT_M, flank[1] - side * ROBOT_STANDOFF_M - face, z])
            return start, start + np.array([0.0, side * (ROBOT_STANDOFF_M + push), 0.0])
        lever = float(np.clip(turn / CORNER_TURN, -1.0, 1.0)) * 0.8 * hy
        toe = centre[:2] + rotation @ np.array([-hx, lever])
        push = min(TAP_GAIN * out, MAX_PUSH_M) + CORNER_GAIN * abs(lever * np.sin(turn))
        start = np.array([toe[0] - ROBOT_STANDOFF_M - hi[0], toe[1] - 0.5 * (lo[1] + hi[1]), z])
        return start, start + np.array([ROBOT_STANDOFF_M + push, 0.0, 0.0])


def shoe_rack_operator(task: ShoeRack, plan: EpisodePlan, env: H2LEnv) -> TappingOperator:
    """The demonstrator of ``plan`` in ``env`` (after ``env.reset`` with the plan's object poses)."""
    shoes, lines = plan.targets["shoes"], plan.targets["line_x"]
    rng = np.random.default_rng([plan.seed, 0x5E1])
    if task.mode == "bimanual":
        hand = "right" if plan.object_poses[shoes[0].name][1] < 0 else "left"
        jobs = [Job(shoes[0], lines[0], partner=shoes[1])]
    else:
        hand = task.mode.removeprefix("unimanual-")
        jobs = [Job(shoe, line) for shoe, line in zip(shoes, lines, strict=True)]
    if env.config.embodiment == "human":
        rig: Any = HumanRig(env, {})
        style = Style.draw(rng, rig.hover, rig.reach_error_m)
        return TappingOperator(rig, env, task, hand, jobs, style, plan.seed)
    rig = LeaningRig(env, float(rng.uniform(*LEAN_M)))
    style = Style.draw(rng, rig.hover, rig.reach_error_m)
    return PokingOperator(rig, env, task, hand, jobs, style, plan.seed)
