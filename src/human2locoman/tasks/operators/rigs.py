"""How a scripted operator's hand paths become XR frames for one embodiment.

Paths are planned in the env's unified frame as *grasp-point* positions (where the fingertips or the
gripper close). A rig turns them into what a headset would stream:

* :class:`HumanRig`: the operator *is* the simulated human, so the XR world is the unified frame; the
  wrist is placed so that the fingertip pinch point (``HumanDemonstrator.pinch_point``) is at the grasp point.
* :class:`RobotRig`: the operator stands at a headset origin and the robot follows by paper eq. 1 (the
  wrist's displacement from its reset pose, scaled, moves the end effector from ``p0``); the grasp point
  is the robot's eef site, so the wrist moves by the grasp point's displacement over the scale.

:class:`PathOperator` is the :class:`ScriptedOperator` that samples the paths through a rig.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Protocol

import numpy as np

from human2locoman import geometry
from human2locoman.contract import BODY, EEF, EEF_POSITION, HANDS
from human2locoman.errors import ConfigError
from human2locoman.sim.human import HumanDemonstrator
from human2locoman.tasks.operators.motion import HandPath, Style
from human2locoman.teleop.mapping import MappingConfig
from human2locoman.teleop.sources.scripted import ScriptedOperator

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv

ROBOT_HEAD = (0.0, 0.0, 1.6)
ROBOT_WRISTS = {"right": (0.35, -0.2, 1.25), "left": (0.35, 0.2, 1.25)}
ROBOT_OPEN_GRIP_RAD = 1.4
"""Gripper angle the robot operator opens to before a grasp (about 6 cm between the pads)."""
ROBOT_OPEN_GAP_M = 0.056
"""The room between the fixed pad and the jaw opened to ``ROBOT_OPEN_GRIP_RAD`` that still closes on an object
(measured: an object centred by it takes a reach error of about 1.2 cm either way, docs/cpu-recipe.md)."""
TURN_S = 1.0
"""The human turns the wrist to the pinch yaw over the first second (while reaching)."""
LEAN_M = (0.025, 0.035)
"""LocoMan: the operator leans in (the torso moves forward this much, m, drawn per episode)"""
LEAN_S = 1.0
TORSO_TURN_S = 0.6
"""LocoMan: the operator leans in over ``LEAN_S`` (s) and turns its torso to each yaw in ``TORSO_TURN_S`` (s)."""


class Rig(Protocol):
    """Per embodiment: how far it hovers before a grasp and how high its carrying path arches (m, both drawn
    per episode), how far it lifts, clears the basket rim and misses its first reach by; how long it holds
    a grip closed on an object before lifting it (s, at speed 1)."""

    hover: tuple[float, float]
    carry_arc: tuple[float, float]
    lift_m: float
    drop_clearance_m: float
    reach_error_m: float
    rest_grip_open: bool
    rise_first_m: float
    hands_take_turns: bool
    close_s: float

    def head(self, t: float) -> np.ndarray: ...

    def grasp_target(self, hand: str, centre: np.ndarray, width: float) -> np.ndarray:
        """``(3,)`` grasp point that holds an object at ``centre`` that is ``width`` m across the pinch."""
        ...

    def approach(self, hover_m: float, error: tuple[float, float]) -> np.ndarray:
        """``(3,)`` offset from the grasp point where the hand first arrives, missing by ``error`` (m)."""
        ...

    def rest(self, hand: str) -> np.ndarray:
        """``(3,)`` the hand's grasp point at reset."""
        ...

    def wrist(self, hand: str, grasp_point: np.ndarray, t: float) -> np.ndarray:
        """``(4, 4)`` the XR wrist pose that puts the hand's grasp point at ``grasp_point`` at time ``t``."""
        ...

    def idle(self, hand: str) -> np.ndarray:
        """``(4, 4)`` the XR wrist pose of a hand that does not take part."""
        ...

    def pinch(self, grip_open: bool) -> float:
        """Thumb-index distance (m) of an open or a closed grip."""
        ...


class HumanRig:
    """The simulated human (``env.agent`` a ``HumanDemonstrator``); ``pinches[hand] = (yaw, width)``: the wrist
    turns by ``yaw`` (rad, about z) and to ``grasp_pitch`` over the first ``TURN_S`` to pinch an object
    ``width`` m wide there."""

    hover = (0.06, 0.1)
    carry_arc = (0.01, 0.08)
    lift_m = 0.12
    drop_clearance_m = 0.06
    reach_error_m = 0.015
    rest_grip_open = True
    rise_first_m = 0.0
    hands_take_turns = False
    close_s = 1.05
    """The fingers need most of it to close on a toy (at the robot's 0.35 s, 17 pinches slipped in a minute)."""
    grasp_above_centre_m = 0.01
    """The pinch closes a little above the centre, so the index tip stays off the table."""
    grasp_pitch = 0.15
    """Wrist pitch (rad) while working: the thumb-index pinch is then about level."""

    def __init__(
        self, env: H2LEnv, pinches: Mapping[str, tuple[float, float]], mapping: MappingConfig | None = None
    ) -> None:
        human = env.agent
        if not isinstance(human, HumanDemonstrator):
            raise ConfigError(f"HumanRig drives the simulated human, not {type(human).__name__}")
        self.mapping = mapping or MappingConfig()
        self._yaws: dict[str, float] = {hand: pinches[hand][0] if hand in pinches else 0.0 for hand in HANDS}
        self._reset = env.default_command()
        self._head = geometry.xyzrpy_to_pose(self._reset[BODY])
        self._wrists: dict[str, np.ndarray] = {hand: geometry.xyzrpy_to_pose(self._reset[EEF[hand]]) for hand in HANDS}
        self._offsets: dict[str, np.ndarray] = {
            hand: human.pinch_point(hand, pinches.get(hand, (0.0, 0.03))[1]) for hand in HANDS
        }

    def head(self, t: float) -> np.ndarray:
        return self._head

    def grasp_target(self, hand: str, centre: np.ndarray, width: float) -> np.ndarray:
        return np.asarray(centre) + np.array([0.0, 0.0, self.grasp_above_centre_m])

    def approach(self, hover_m: float, error: tuple[float, float]) -> np.ndarray:
        """From above (x and y missed)."""
        return np.array([error[0], error[1], hover_m])

    def rest(self, hand: str) -> np.ndarray:
        wrist = self._wrists[hand]
        return wrist[:3, :3] @ self._offsets[hand] + wrist[:3, 3]

    def wrist(self, hand: str, grasp_point: np.ndarray, t: float) -> np.ndarray:
        turn = min(1.0, t / TURN_S)
        rest = self._wrists[hand][:3, :3]
        pitch = geometry.rot_y(turn * (self.grasp_pitch - geometry.matrix_to_rpy(rest)[1]))
        rotation = geometry.rot_z(turn * self._yaws[hand]) @ rest @ pitch
        return geometry.make_pose(rotation, grasp_point - rotation @ self._offsets[hand])

    def idle(self, hand: str) -> np.ndarray:
        return self._wrists[hand]

    def pinch(self, grip_open: bool) -> float:
        return self.mapping.pinch.tip_open_m if grip_open else self.mapping.pinch.tip_closed_m


class RobotRig:
    """LocoMan teleoperated by eq. 1 from a standing operator (``env.agent`` a ``LocoManRobot``).

    Its grippers point forward and close sideways (along y). Standing on three legs (unimanual) the gripper
    comes in from behind, level with the object; kneeling up (bimanual) it comes down from above."""

    hover = (0.045, 0.06)
    carry_arc = (0.005, 0.03)
    lift_m = 0.045
    drop_clearance_m = 0.045
    reach_error_m = 0.005
    rest_grip_open = False
    """The gripper stays closed until it is near the object (an open jaw sweeps a wide space)."""
    rise_first_m = 0.0
    """Kneeling, the hand first rises by this much so that the palm (behind and below the grasp centre) clears
    the objects on its way."""
    hands_take_turns = False
    """Kneeling, the front feet collide when both grippers are near the middle: the left hand waits over its toy
    until the right has carried its own over and left the basket. The order is fixed: drawn at random, nothing at
    the hover would tell a policy which hand moves first (docs/cpu-recipe.md). Picking the left toy up while the
    right carries knocks the toys off (21 of 41 seeds failed)."""
    close_s = 0.35
    """The jaw stops on a toy in about 0.2 s. A longer wait, with nothing in the observation to time it, is one a
    policy trained on it stalls in (docs/cpu-recipe.md)."""
    grasp_above_centre_m = 0.003
    pad_offset_m = 0.015
    """The fixed pad's inner face is this far to the side of the eef site (+y for the right gripper, -y left);
    the jaw closes from the other side."""
    pad_clearance_m = 0.004
    """The least room left between the fixed pad and the object."""

    def __init__(self, env: H2LEnv, mapping: MappingConfig | None = None, centre_in_jaws: bool = False) -> None:
        self.mapping = mapping or MappingConfig()
        self.centre_in_jaws = centre_in_jaws
        self.from_above = env.config.mode == "bimanual"
        if self.from_above:
            self.hover = (0.05, 0.07)
            self.rise_first_m = 0.05
            self.hands_take_turns = True
            self.grasp_above_centre_m = 0.008
        self._p0 = env.default_command()
        self._head = geometry.make_pose(np.eye(3), ROBOT_HEAD)

    def head(self, t: float) -> np.ndarray:
        return self._head

    def grasp_target(self, hand: str, centre: np.ndarray, width: float) -> np.ndarray:
        """The object's side just clear of the fixed pad, or with ``centre_in_jaws`` midway between the pad and
        the open jaw, so that the closing jaw presses it against the pad."""
        side = 1.0 if hand == "right" else -1.0
        clearance = self.pad_clearance_m
        if self.centre_in_jaws:
            clearance = max(clearance, (ROBOT_OPEN_GAP_M - width) / 2.0)
        lateral = side * (width / 2.0 + clearance - self.pad_offset_m)
        return np.asarray(centre) + np.array([0.0, lateral, self.grasp_above_centre_m])

    def approach(self, hover_m: float, error: tuple[float, float]) -> np.ndarray:
        """From behind (y and z missed) or, kneeling, from above (x and y missed)."""
        if self.from_above:
            return np.array([error[0], error[1], hover_m])
        return np.array([-hover_m, error[0], abs(error[1])])

    def rest(self, hand: str) -> np.ndarray:
        return np.asarray(self._p0[EEF_POSITION[hand]], dtype=np.float64).copy()

    def wrist(self, hand: str, grasp_point: np.ndarray, t: float) -> np.ndarray:
        displacement = (np.asarray(grasp_point) - self.rest(hand)) / self.mapping.eef_translation_scale
        return geometry.make_pose(np.eye(3), np.asarray(ROBOT_WRISTS[hand]) + displacement)

    def idle(self, hand: str) -> np.ndarray:
        return geometry.make_pose(np.eye(3), ROBOT_WRISTS[hand])

    def pinch(self, grip_open: bool) -> float:
        angle = ROBOT_OPEN_GRIP_RAD if grip_open else self.mapping.pinch.gripper_closed_rad
        return self.mapping.pinch.tip_distance(angle)


class LeaningRig(RobotRig):
    """:class:`RobotRig` whose operator leans in over the first ``LEAN_S`` and turns before each tap: the
    head follows a path of ``(forward m, 0, yaw rad)`` keyframes, scaled so that the torso (eq. 1) moves
    forward by ``lean_m`` and turns by the yaws given to :meth:`turn`."""

    def __init__(self, env: H2LEnv, lean_m: float) -> None:
        super().__init__(env)
        lean = np.array([lean_m / self.mapping.torso_translation_scale, 0.0, 0.0])
        self.posture = HandPath().add(0.0, np.zeros(3), False).add(LEAN_S, lean, False)

    def turn(self, yaw: float, start_s: float) -> None:
        """Turn the torso to ``yaw`` (rad) over ``TORSO_TURN_S`` from ``start_s`` (or once the last turn is done)."""
        last = self.posture.positions[-1]
        self.posture.hold(start_s - self.posture.end_s)
        self.posture.add(TORSO_TURN_S, np.array([last[0], 0.0, yaw / self.mapping.torso_rotation_scale]), False)

    def head(self, t: float) -> np.ndarray:
        forward, _, yaw = self.posture.at(t)[0]
        return geometry.make_pose(geometry.rot_z(yaw), np.asarray(ROBOT_HEAD) + np.array([forward, 0.0, 0.0]))


class PathOperator(ScriptedOperator):
    """XR frames of hands following ``paths`` (grasp points, unified frame) through ``rig``; hands without a
    path stay at their idle pose, open. ``duration_s``: when the demonstration ends."""

    def __init__(self, rig: Rig, paths: Mapping[str, HandPath], styles: Mapping[str, Style], tail_s: float = 0.3):
        super().__init__()
        self.rig = rig
        self.paths = dict(paths)
        self.styles = dict(styles)
        self.duration_s = max(path.end_s for path in self.paths.values()) + tail_s

    def head_pose(self, t: float) -> np.ndarray:
        return np.asarray(self.rig.head(t))

    def wrist_pose(self, hand: str, t: float) -> np.ndarray:
        if hand not in self.paths:
            return np.asarray(self.rig.idle(hand))
        position, _ = self.paths[hand].at(t)
        return np.asarray(self.rig.wrist(hand, position + self.styles[hand].tremor(t), t))

    def pinch_distance(self, hand: str, t: float) -> float:
        grip_open = self.paths[hand].at(t)[1] if hand in self.paths else True
        return float(self.rig.pinch(grip_open))
