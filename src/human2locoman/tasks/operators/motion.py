"""Hand paths of a scripted demonstrator: eased keyframes of a grasp point and a grip, with human-like variability.

A :class:`HandPath` is a list of keyframes ``(arrival time, grasp-point position (3,), grip open?)``;
between keyframes the position is eased (smoothstep) and the grip switches at the start of the segment
that changes it. :class:`Style` draws one episode's variability from a seed: overall speed, pauses, path
height, the arc of carrying paths, reach errors that a later keyframe corrects, and a small hand tremor.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from human2locoman import geometry
from human2locoman.errors import ConfigError

UP = np.array([0.0, 0.0, 1.0])
FORWARD = np.array([1.0, 0.0, 0.0])
"""The unified frame's up and forward (unit)."""


def later(times: list[float], duration_s: float) -> float:
    """The time of a keyframe ``duration_s`` (at least 0) after the last of ``times`` (after 0 if none)."""
    return (times[-1] if times else 0.0) + max(duration_s, 0.0)


def eased_segment(times: list[float], t: float) -> tuple[int, float]:
    """Where ``t`` falls among keyframe ``times`` (increasing): ``k``, the first keyframe after ``t`` (0 before the
    first, ``len(times)`` from the last on), and between keyframes ``k - 1`` and ``k`` the smoothstep-eased fraction
    of the way (0 outside them)."""
    k = int(np.searchsorted(times, t, side="right"))
    if k == 0 or k >= len(times):
        return k, 0.0
    span = times[k] - times[k - 1]
    s = (t - times[k - 1]) / span if span > 0 else 1.0
    return k, s * s * (3.0 - 2.0 * s)


@dataclass(frozen=True)
class Style:
    """One demonstrator's manner for an episode (all drawn by :meth:`draw`)."""

    speed: float = 1.0
    pause_s: float = 0.2
    hover_m: float = 0.08
    arc_m: float = 0.03
    reach_error_m: tuple[float, float] = (0.0, 0.0)
    tremor_m: float = 0.0
    tremor_hz: tuple[float, float, float] = (1.3, 1.7, 2.1)
    phase: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not (self.speed > 0 and self.pause_s >= 0 and self.hover_m > 0 and self.tremor_m >= 0 and self.arc_m >= 0):
            raise ConfigError(f"operator style needs speed > 0, pause, arc, tremor >= 0, hover > 0, got {self}")

    @classmethod
    def draw(
        cls,
        rng: np.random.Generator,
        hover: tuple[float, float],
        max_error_m: float,
        arc: tuple[float, float] = (0.03, 0.03),
    ) -> Style:
        """A random style: speed 0.8 .. 1.25, pauses 0.1 .. 0.4 s, hover height in ``hover`` (m), how high the
        carrying path arches in ``arc`` (m), a reach error up to ``max_error_m`` in the plane, tremor up to
        1.5 mm."""
        angle = rng.uniform(0.0, 2.0 * np.pi)
        error = rng.uniform(0.3, 1.0) * max_error_m
        return cls(
            speed=float(rng.uniform(0.8, 1.25)),
            pause_s=float(rng.uniform(0.1, 0.4)),
            hover_m=float(rng.uniform(*hover)),
            arc_m=float(rng.uniform(*arc)),
            reach_error_m=(float(error * np.cos(angle)), float(error * np.sin(angle))),
            tremor_m=float(rng.uniform(0.0, 0.0015)),
            tremor_hz=tuple(float(f) for f in rng.uniform(0.8, 2.5, 3)),  # type: ignore[arg-type]
            phase=tuple(float(p) for p in rng.uniform(0.0, 2.0 * np.pi, 3)),  # type: ignore[arg-type]
        )

    def tremor(self, t: float) -> np.ndarray:
        """``(3,)`` the hand's tremor offset at ``t`` (m)."""
        return self.tremor_m * np.sin(2.0 * np.pi * np.asarray(self.tremor_hz) * t + np.asarray(self.phase))


@dataclass
class HandPath:
    """Keyframes of one hand: ``times (K,)`` increasing, ``positions (K, 3)``, ``grips (K,)`` True = open."""

    times: list[float] = field(default_factory=list)
    positions: list[np.ndarray] = field(default_factory=list)
    grips: list[bool] = field(default_factory=list)

    def add(self, duration_s: float, position: np.ndarray, grip_open: bool) -> HandPath:
        """Append a keyframe reached ``duration_s`` after the previous one (the first one is at time ``duration_s``)."""
        self.times.append(later(self.times, duration_s))
        self.positions.append(np.asarray(position, dtype=np.float64).copy())
        self.grips.append(bool(grip_open))
        return self

    def hold(self, duration_s: float, grip_open: bool | None = None) -> HandPath:
        """Stay where the last keyframe is for ``duration_s`` (optionally changing the grip)."""
        return self.add(duration_s, self.positions[-1], self.grips[-1] if grip_open is None else grip_open)

    @property
    def end_s(self) -> float:
        return self.times[-1] if self.times else 0.0

    def at(self, t: float) -> tuple[np.ndarray, bool]:
        """Position ``(3,)`` and grip (True = open) at time ``t``."""
        if not self.times:
            raise ConfigError("a hand path needs at least one keyframe")
        k, s = eased_segment(self.times, t)
        if k == 0:
            return self.positions[0].copy(), self.grips[0]
        if k >= len(self.times):
            return self.positions[-1].copy(), self.grips[-1]
        position = self.positions[k - 1] + s * (self.positions[k] - self.positions[k - 1])
        return position, self.grips[k]


@dataclass
class TiltPath:
    """Roll keyframes of one wrist about a unified-frame ``axis (3,)`` (unit): ``times (K,)`` increasing,
    ``angles (K,)`` (rad), eased (smoothstep) in between like :class:`HandPath`; 0 before the first."""

    axis: np.ndarray
    times: list[float] = field(default_factory=list)
    angles: list[float] = field(default_factory=list)

    def add(self, duration_s: float, angle: float) -> TiltPath:
        """Reach ``angle`` ``duration_s`` after the previous keyframe (the first one is at time ``duration_s``)."""
        self.times.append(later(self.times, duration_s))
        self.angles.append(float(angle))
        return self

    def at(self, t: float) -> float:
        """The roll (rad) at time ``t``."""
        k, s = eased_segment(self.times, t)
        if k == 0:
            return 0.0
        if k >= len(self.times):
            return self.angles[-1]
        return self.angles[k - 1] + s * (self.angles[k] - self.angles[k - 1])

    def rotation(self, t: float) -> np.ndarray:
        """``(3, 3)`` the roll at ``t`` as a rotation about ``axis``."""
        return geometry.axis_angle_to_matrix(np.asarray(self.axis, dtype=np.float64) * self.at(t))


class Resting(Protocol):
    """Where a rig's hands start: :meth:`rest` grasp points, :attr:`rest_grip_open` grips."""

    rest_grip_open: bool

    def rest(self, hand: str) -> np.ndarray: ...


class Choreography:
    """The hands' paths and wrist rolls for one episode, kept in step, with the episode's random generator: each
    of ``styles``' hands starts at ``rig``'s rest and rolls about ``axes[hand] (3,)`` (unit)."""

    def __init__(
        self, rig: Resting, styles: dict[str, Style], rng: np.random.Generator, axes: Mapping[str, np.ndarray]
    ) -> None:
        self.rig, self.styles, self.rng = rig, styles, rng
        self.paths = {hand: HandPath().add(0.0, rig.rest(hand), rig.rest_grip_open) for hand in styles}
        self.rolls = {hand: TiltPath(axes[hand]).add(0.0, 0.0) for hand in styles}

    def seconds(self, hand: str, base: float) -> float:
        """``base`` seconds at this hand's speed, jittered by +-10 %."""
        return base * float(self.rng.uniform(0.9, 1.1)) / self.styles[hand].speed

    def add(self, hand: str, base_s: float, position: np.ndarray, grip_open: bool, roll: float | None = None) -> None:
        """Move to ``position`` (and roll to ``roll``) in ``base_s`` at this hand's speed."""
        duration = self.seconds(hand, base_s)
        self.paths[hand].add(duration, position, grip_open)
        rolls = self.rolls[hand]
        rolls.add(duration, rolls.angles[-1] if roll is None else roll)

    def hold(self, hand: str, duration_s: float, grip_open: bool | None = None) -> None:
        """Stay put (and keep the roll) for ``duration_s``, optionally changing the grip."""
        self.paths[hand].hold(duration_s, grip_open)
        self.rolls[hand].add(duration_s, self.rolls[hand].angles[-1])

    def sync(self, extra_s: float = 0.0) -> float:
        """Both hands wait for the later one (and ``extra_s`` more); the time they then start again."""
        end_s = max(path.end_s for path in self.paths.values()) + extra_s
        for hand, path in self.paths.items():
            self.hold(hand, end_s - path.end_s)
        return end_s

    def carry(self, hand: str, target: np.ndarray, over_m: float = 0.0) -> None:
        """Carry the held cup along an arc (at least ``over_m`` above both ends) to ``target``."""
        start = self.paths[hand].positions[-1]
        middle = 0.5 * (start + target) + self.styles[hand].arc_m * UP
        middle[2] = max(middle[2], max(start[2], target[2]) + over_m)
        self.add(hand, 0.6, middle, False)
        self.add(hand, 0.6, target, False)
