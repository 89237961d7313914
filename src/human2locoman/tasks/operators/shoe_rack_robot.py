"""LocoMan's scripted shoe-rack demonstrator (:class:`PokingOperator`, through eq. 1 and the whole-body
controller), built on the human's :class:`.shoe_rack.TappingOperator`: with its closed, forward-pointing
gripper it leans in and turns its torso toward each tap (:class:`LeaningRig`, the head moves), taps the side
of the toe while a turned shoe still sticks out of the rack (the gripper does not reach deep inside), then
pokes the toe in, on its protruding half for the last few degrees.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

from human2locoman import geometry
from human2locoman.tasks.base import EpisodePlan, Item, body_position
from human2locoman.tasks.operators.motion import HandPath, Style
from human2locoman.tasks.operators.rigs import LEAN_M, LeaningRig
from human2locoman.tasks.operators.shoe_rack import (
    FRONT_CLEARANCE_M,
    MAX_PUSH_M,
    SHOE_RACK_STREAM,
    SIDE_EXTRA_M,
    TAP_GAIN,
    Job,
    TappingOperator,
    shoe_rack_jobs,
)
from human2locoman.tasks.shoe_rack import ShoeRack, body_yaw, footprint_extents

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv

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


def shoe_rack_robot_operator(task: ShoeRack, plan: EpisodePlan, env: H2LEnv) -> PokingOperator:
    """LocoMan's demonstrator of ``plan`` in ``env`` (after ``env.reset`` with the plan's object poses)."""
    hand, jobs = shoe_rack_jobs(task, plan)
    rng = np.random.default_rng([plan.seed, SHOE_RACK_STREAM])
    rig = LeaningRig(env, float(rng.uniform(*LEAN_M)))
    style = Style.draw(rng, rig.hover, rig.reach_error_m)
    return PokingOperator(rig, env, task, hand, jobs, style, plan.seed)
