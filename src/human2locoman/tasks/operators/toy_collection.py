"""The scripted toy-collection demonstrator: reach toward the toy, correct, close in, grasp, lift, carry, release.

Each active hand gets its own :class:`Style` (speed, pauses, approach distance, a reach error corrected
before closing in, tremor) drawn from the episode seed, so episodes differ the way a person's do. The
human pinches from above with the wrist turned across the toy's narrow side; the robot comes in from
behind with its forward-pointing gripper open and presses the toy against its fixed pad.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from human2locoman import geometry
from human2locoman.tasks.base import EpisodePlan, Item
from human2locoman.tasks.operators.motion import HandPath, Style
from human2locoman.tasks.operators.rigs import HumanRig, PathOperator, RobotRig
from human2locoman.tasks.toy_collection import ToyCollection

CARRY_ARC_M = 0.03
"""Extra height at the middle of the carry, over the straight line."""


def toy_collection_operator(task: ToyCollection, plan: EpisodePlan, env: Any) -> PathOperator:
    """The demonstrator of ``plan`` in ``env`` (after ``env.reset`` with the plan's object poses)."""
    rng = np.random.default_rng([plan.seed, 0x70C])
    yaws = {hand: float(plan.object_poses[toy.name][5]) for hand, toy in plan.targets.items()}
    if env.config.embodiment == "human":
        pinches = {hand: _pinch(toy, yaws[hand]) for hand, toy in plan.targets.items()}
        widths = {hand: width for hand, (_, width) in pinches.items()}
        rig: Any = HumanRig(env, pinches)
    else:
        widths = {hand: _width_across_y(toy, yaws[hand]) for hand, toy in plan.targets.items()}
        rig = RobotRig(env)
    to_unified = geometry.pose_inverse(env.agent.unified_frame)
    drop = geometry.transform_points(to_unified, task.layout.basket.drop_point()[None])[0]
    paths, styles = {}, {}
    for hand, toy in plan.targets.items():
        style = Style.draw(rng, rig.hover, rig.reach_error_m)
        grasp = rig.grasp_target(hand, env.object_pose(toy.name)[:3], widths[hand])
        paths[hand] = _pick_and_place(rig, hand, grasp, toy.half_height, drop, style, rng)
        styles[hand] = style
    return PathOperator(rig, paths, styles)


def _pick_and_place(
    rig: Any, hand: str, grasp: np.ndarray, half_height: float, drop: np.ndarray, style: Style, rng: np.random.Generator
) -> HandPath:
    def seconds(base: float) -> float:
        return base * float(rng.uniform(0.9, 1.1)) / style.speed

    up = np.array([0.0, 0.0, 1.0])
    ready = grasp + rig.approach(style.hover_m, (0.0, 0.0))
    missed = grasp + rig.approach(style.hover_m, style.reach_error_m)
    lifted = grasp + rig.lift_m * up
    over_basket = drop + (rig.drop_clearance_m + half_height) * up
    carry_mid = 0.5 * (lifted + over_basket) + CARRY_ARC_M * up
    rest = rig.rest(hand)
    path = HandPath().add(0.0, rest, True)
    path.add(seconds(1.0), missed, True).add(seconds(0.35), ready, True).hold(style.pause_s)
    path.add(seconds(0.6), grasp, True).hold(0.15).hold(seconds(0.8), False).hold(style.pause_s, False)
    path.add(seconds(0.5), lifted, False).add(seconds(0.45), carry_mid, False).add(seconds(0.45), over_basket, False)
    path.hold(style.pause_s, False).hold(seconds(0.3), True).hold(0.2, True)
    path.add(seconds(0.6), 0.5 * (over_basket + rest) + 0.03 * up, True).add(seconds(0.4), rest, True)
    return path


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
