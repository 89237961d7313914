"""The scripted toy-collection demonstrator: reach toward the toy, correct, close in, grasp, lift, carry, release.

Each active hand gets its own :class:`Style` (speed, pauses, approach distance, a reach error corrected
before closing in, tremor) drawn from the episode seed, so episodes differ the way a person's do. The
human pinches from above with the wrist turned across the toy's narrow side; the robot comes in from
behind with its forward-pointing gripper open, the toy midway between its jaws, and presses the toy against
its fixed pad.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from human2locoman import geometry
from human2locoman.contract import HANDS
from human2locoman.tasks.base import EpisodePlan, Item
from human2locoman.tasks.operators.motion import HandPath, Style
from human2locoman.tasks.operators.rigs import HumanRig, PathOperator, Rig, RobotRig
from human2locoman.tasks.toy_collection import ToyCollection

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv


def toy_collection_operator(task: ToyCollection, plan: EpisodePlan, env: H2LEnv) -> PathOperator:
    """The demonstrator of ``plan`` in ``env`` (after ``env.reset`` with the plan's object poses)."""
    rng = np.random.default_rng([plan.seed, 0x70C])
    yaws = {hand: float(plan.object_poses[toy.name][5]) for hand, toy in plan.targets.items()}
    if env.config.embodiment == "human":
        pinches = {hand: _pinch(toy, yaws[hand]) for hand, toy in plan.targets.items()}
        widths = {hand: width for hand, (_, width) in pinches.items()}
        rig: Rig = HumanRig(env, pinches)
    else:
        widths = {hand: _width_across_y(toy, yaws[hand]) for hand, toy in plan.targets.items()}
        rig = RobotRig(env, centre_in_jaws=True)
    to_unified = geometry.pose_inverse(env.agent.unified_frame)
    paths: dict[str, HandPath] = {}
    styles: dict[str, Style] = {}
    basket_free_s = 0.0
    for hand in (h for h in HANDS if h in plan.targets):  # the right hand first: hands that take turns keep it
        toy = plan.targets[hand]
        style = Style.draw(rng, rig.hover, rig.reach_error_m, rig.carry_arc)
        grasp = rig.grasp_target(hand, env.object_pose(toy.name)[:3], widths[hand])
        drop = geometry.transform_points(to_unified, _drop_point(task, hand)[None])[0]
        path, clear_s = _pick_and_place(rig, hand, grasp, toy.half_height, drop, style, rng, basket_free_s)
        paths[hand], styles[hand] = path, style
        if rig.hands_take_turns:
            basket_free_s = clear_s
    return PathOperator(rig, paths, styles)


def _drop_point(task: ToyCollection, hand: str) -> np.ndarray:
    """``(3,)`` world point over the basket where ``hand`` lets go: the centre, or with two hands well inside
    the hand's own half (so the two grippers keep apart)."""
    basket = task.layout.basket
    point = basket.drop_point()
    if task.mode == "bimanual":
        point[1] += (-0.7 if hand == "right" else 0.7) * basket.half[1]
    return point


def _pick_and_place(
    rig: Rig,
    hand: str,
    grasp: np.ndarray,
    half_height: float,
    drop: np.ndarray,
    style: Style,
    rng: np.random.Generator,
    carry_after_s: float = 0.0,
) -> tuple[HandPath, float]:
    """The hand's path, waiting over the toy so that it carries it over no earlier than ``carry_after_s``, and
    the time (s) at which it has left the basket again."""

    def seconds(base: float) -> float:
        return base * float(rng.uniform(0.9, 1.1)) / style.speed

    up = np.array([0.0, 0.0, 1.0])
    ready = grasp + rig.approach(style.hover_m, (0.0, 0.0))
    missed = grasp + rig.approach(style.hover_m, style.reach_error_m)
    lifted = grasp + rig.lift_m * up
    over_basket = drop + (rig.drop_clearance_m + half_height) * up
    carry_mid = 0.5 * (lifted + over_basket) + style.arc_m * up
    rest = rig.rest(hand)
    path = HandPath().add(0.0, rest, rig.rest_grip_open)
    if rig.rise_first_m > 0:
        path.add(seconds(0.4), rest + rig.rise_first_m * up, rig.rest_grip_open)
    path.add(seconds(1.0), missed, rig.rest_grip_open).add(seconds(0.35), ready, True).hold(style.pause_s)
    descend_s, close_s, lift_s = seconds(0.6), seconds(rig.close_s), seconds(0.5)
    pick_s = descend_s + 0.15 + close_s + lift_s
    if path.end_s + pick_s < carry_after_s:
        path.hold(carry_after_s - pick_s - path.end_s)
    path.add(descend_s, grasp, True).hold(0.15).hold(close_s, False)
    path.add(lift_s, lifted, False)
    path.add(seconds(0.45), carry_mid, False).add(seconds(0.45), over_basket, False)
    path.hold(style.pause_s, False).hold(seconds(0.3), True).hold(0.2, True)
    path.add(seconds(0.6), 0.5 * (over_basket + rest) + 0.03 * up, True)
    clear_s = path.end_s
    path.add(seconds(0.4), rest, True)
    return path, clear_s


def _pinch(toy: Item, yaw: float) -> tuple[float, float]:
    """``(wrist yaw, width)`` (rad, m) to pinch ``toy`` resting at ``yaw`` across its narrow side (the human
    pinches along the wrist's x axis)."""
    if toy.shape != "box":
        return 0.0, toy.grasp_width
    narrow = yaw if toy.size[0] <= toy.size[1] else yaw + np.pi / 2.0
    return float((narrow + np.pi / 2.0) % np.pi - np.pi / 2.0), toy.grasp_width


def _width_across_y(toy: Item, yaw: float) -> float:
    """Extent (m) along the unified y axis of ``toy`` resting at ``yaw`` (the robot's jaws close along y)."""
    if toy.shape != "box":
        return toy.grasp_width
    return float(2.0 * (toy.size[0] * abs(np.sin(yaw)) + toy.size[1] * abs(np.cos(yaw))))
