"""The scripted shoe-rack demonstrator: taps shoes into line, looking at each shoe before every tap.

Pushing is not open-loop repeatable (a shoe turns and slides as it is pushed), so the operator works
like a person: it looks at the shoe before each tap. While the shoe sticks out it pushes the toe's centre
in by a little less than the error; while it is turned it taps the side of the toe; once it is in line the
hand moves on (unimanual: backs out and down to the lower level, the second shoe) and finally back to
rest. The pinch stays closed (the index and thumb pads are the human's colliding fingertips). Every
episode draws a :class:`Style` (speed, pauses, tremor) and per-tap jitter from its seed; the simulation
is deterministic, so the same seed gives the same episode.

LocoMan's demonstrator, built on this one, is in :mod:`.shoe_rack_robot`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from human2locoman import geometry
from human2locoman.tasks.base import EpisodePlan, Item, body_position
from human2locoman.tasks.operators.motion import HandPath, Style
from human2locoman.tasks.operators.rigs import HumanRig, PathOperator, Rig
from human2locoman.tasks.shoe_rack import ShoeRack, body_yaw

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
SHOE_RACK_STREAM = 0x5E1
"""The random stream (with the plan's seed) of an episode's style, for either body."""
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

    def __init__(self, rig: Rig, env: H2LEnv, task: ShoeRack, hand: str, jobs: list[Job], style: Style, seed: int):
        self.env, self.task, self.hand, self.jobs = env, task, hand, list(jobs)
        self.rng = np.random.default_rng([seed, 0x5E0])
        self.to_unified = geometry.pose_inverse(env.agent.unified_frame)
        self._last_shoe: Item | None = None
        self._last_turn: float | None = None
        self._side_extra = SIDE_EXTRA_M
        super().__init__(rig, {hand: HandPath().add(0.0, rig.rest(hand), False)}, {hand: style})
        self.duration_s = (1.5 + len(jobs) * TAPS_PER_SHOE * TAP_S) / style.speed

    def wrist_pose(self, hand: str, t: float) -> np.ndarray:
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


def shoe_rack_jobs(task: ShoeRack, plan: EpisodePlan) -> tuple[str, list[Job]]:
    """The hand that taps and its jobs, in order: bimanual, the hand on the first shoe's side brings it level
    with the other; unimanual, the mode's hand brings each shoe to its line."""
    shoes, lines = plan.targets["shoes"], plan.targets["line_x"]
    if task.mode == "bimanual":
        hand = "right" if plan.object_poses[shoes[0].name][1] < 0 else "left"
        return hand, [Job(shoes[0], lines[0], partner=shoes[1])]
    return task.mode.removeprefix("unimanual-"), [Job(shoe, line) for shoe, line in zip(shoes, lines, strict=True)]


def shoe_rack_operator(task: ShoeRack, plan: EpisodePlan, env: H2LEnv) -> TappingOperator:
    """The human demonstrator of ``plan`` in ``env`` (after ``env.reset`` with the plan's object poses)."""
    hand, jobs = shoe_rack_jobs(task, plan)
    rng = np.random.default_rng([plan.seed, SHOE_RACK_STREAM])
    rig = HumanRig(env, {})
    style = Style.draw(rng, rig.hover, rig.reach_error_m)
    return TappingOperator(rig, env, task, hand, jobs, style, plan.seed)
