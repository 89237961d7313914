"""Pouring (paper Sec. IV-A, Pour-Bi): pick up two cups, pour a ball from one into the other, put both down.

Bimanual only. Two cups of the set stand at random spots of two table areas (the right hand's and the
left hand's); the ball starts at the bottom of one of them (the *source*, either hand's), to be poured into
the other (the *receiver*). A cup is hollow: a compound object (a bottom disc and a ring of thin wall boxes,
:func:`~human2locoman.sim.scene.hollow_cylinder_parts`) inside its envelope cylinder ``size`` (radius, half
height), with ``wall`` and ``bottom`` thicknesses from its config entry, and optionally a ``handle``: a box
standing on its base at its back (-x, towards the embodiment), which a gripper can close on. The ball is *in* a
cup when its centre is inside the cup's cavity: within the inner radius of the axis, above the bottom's top face
and below the rim (in the cup's own frame, so a tilted cup still holds it). The episode's ball is drawn among
the set's balls that fit both drawn cups (:meth:`Cavity.fits`).

Substeps: ``pick_up`` (both cups lifted ``lift`` above their resting height, each within
``grasp_distance`` of its hand's grasp point), ``pour`` (the ball in the receiver, not in the source),
``place`` (both cups upright within ``upright_tilt``, back at their resting height within
``rest_tolerance``, let go, the ball still in the receiver).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from human2locoman import geometry
from human2locoman.contract import HANDS
from human2locoman.errors import ConfigError
from human2locoman.sim.scene import GeomPart, ObjectSpec, hollow_cylinder_parts
from human2locoman.tasks.base import (
    FALLEN_M,
    Area,
    EpisodePlan,
    Item,
    Task,
    body_position,
    chosen,
    fixture_from_dict,
    grasp_point,
    park_pose,
    sample_positions,
)
from human2locoman.tasks.shoe_rack import body_rotation

if TYPE_CHECKING:
    from collections.abc import Iterator

    from human2locoman.sim.env import H2LEnv

DEFAULT_WALL_M = 0.003
DEFAULT_BOTTOM_M = 0.004


@dataclasses.dataclass(frozen=True)
class Cavity:
    """The inside of a hollow cup of envelope ``radius`` and ``half_height`` (m), ``wall`` and ``bottom`` thick,
    in the cup's frame (origin at the envelope's centre, z along its axis)."""

    radius: float
    half_height: float
    wall: float
    bottom: float

    def contains(self, local: np.ndarray) -> bool:
        """Whether the point ``local (3,)`` (cup frame) is inside the cavity."""
        inside_wall = np.hypot(local[0], local[1]) <= self.radius - self.wall
        return bool(inside_wall and self.bottom - self.half_height <= local[2] <= self.half_height)

    @property
    def floor_z(self) -> float:
        """Height of the bottom's top face in the cup frame (m)."""
        return self.bottom - self.half_height

    def fits(self, ball_radius: float) -> bool:
        """Whether a ball of ``ball_radius`` (m) fits: at most half the inner width across, and resting on the
        bottom with its centre below the rim by at least its radius."""
        depth = 2.0 * self.half_height - self.bottom
        return 2.0 * ball_radius <= self.radius - self.wall and 2.0 * ball_radius <= depth


def handle_part(radius: float, half_height: float, wall: float, handle: tuple[float, float, float]) -> GeomPart:
    """The box ``handle`` (half length along x, half width, half height; m) of a cup of envelope ``radius`` and
    ``half_height``: on the cup's back (-x), standing on its base, reaching into the wall by half its thickness."""
    length, _, height = handle
    if min(handle) <= 0:
        raise ConfigError(f"handle half sizes must be positive, got {list(handle)}")
    if height > half_height:
        raise ConfigError(f"a handle {2 * height} m high does not fit a cup {2 * half_height} m high")
    return GeomPart("box", handle, (-(radius - wall / 2.0 + length), 0.0, height - half_height))


def _items(config: dict[str, Any], key: str, shape: str) -> dict[str, Item]:
    items = {}
    for i, raw in enumerate(config.get(key, [])):
        item = Item.from_dict({"shape": shape, **raw}, f"{key}[{i}]")
        if item.shape != shape:
            raise ConfigError(f"{key}[{i}]: must be a {shape}")
        items[item.name] = item
    return items


def _cups(config: dict[str, Any]) -> tuple[dict[str, Item], dict[str, Cavity], dict[str, GeomPart]]:
    """The hollow cups of the config (``size`` radius + half height, optional ``wall`` and ``bottom``, m, and
    ``handle`` half sizes), their cavities and their handles (cups that have one), by name."""
    items, cavities, handles = {}, {}, {}
    for i, raw in enumerate(config.get("cups", [])):
        where = f"cups[{i}]"
        if not isinstance(raw, dict) or "parts" in raw:
            raise ConfigError(f"{where}: a cup is a mapping with size and wall thickness (its parts follow from them)")
        fields = dict(raw)
        try:
            wall, bottom = float(fields.pop("wall", DEFAULT_WALL_M)), float(fields.pop("bottom", DEFAULT_BOTTOM_M))
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: wall and bottom must be numbers (m)") from None
        raw_handle = fields.pop("handle", None)
        item = Item.from_dict({"shape": "cylinder", **fields}, where)
        if item.shape != "cylinder":
            raise ConfigError(f"{where}: must be a cylinder")
        radius, half_height = item.size
        try:
            parts = hollow_cylinder_parts(radius, half_height, wall, bottom)
            if raw_handle is not None:
                handles[item.name] = handle_part(radius, half_height, wall, _half_sizes(raw_handle, f"{where}.handle"))
                parts = (*parts, handles[item.name])
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        items[item.name] = dataclasses.replace(item, parts=parts)
        cavities[item.name] = Cavity(radius, half_height, wall, bottom)
    return items, cavities, handles


def _half_sizes(raw: Any, where: str) -> tuple[float, float, float]:
    try:
        values = tuple(float(v) for v in raw)
    except (TypeError, ValueError):
        values = ()
    if len(values) != 3:
        raise ConfigError(f"{where}: expected 3 half sizes (m), got {raw!r}")
    return values[0], values[1], values[2]


class Pouring(Task):
    """Bimanual pouring for ``body`` with the cups and balls of ``object_set``."""

    name = "pouring"
    substeps = ("pick_up", "pour", "place")

    def __init__(self, config: dict[str, Any], body: str, mode: str, object_set: str) -> None:
        super().__init__(body, mode, object_set)
        if mode != "bimanual":
            raise ConfigError(f"pouring is a bimanual task, got mode {mode!r}")
        self.config = config
        sets = config.get("sets", {})
        if object_set not in sets:
            raise ConfigError(f"pouring: unknown object set {object_set!r} (known: {sorted(sets)})")
        picked = sets[object_set] or {}
        cups, self.cavities, self.handles = _cups(config)
        self.cups = chosen(cups, picked.get("cups"), f"pouring: sets.{object_set}.cups", 2)
        self.balls = chosen(_items(config, "balls", "sphere"), picked.get("balls"), f"pouring: sets.{object_set}.balls")
        for i, first in enumerate(self.cups):
            for second in self.cups[i + 1 :]:
                if not self.fitting_balls(first, second):
                    raise ConfigError(f"pouring: sets.{object_set}: no ball fits both {first.name} and {second.name}")
        self.lift = float(config.get("lift", 0.04))
        self.grasp_distance = float(config.get("grasp_distance", 0.08))
        self.upright_tilt = float(config.get("upright_tilt", 0.25))
        self.rest_tolerance = float(config.get("rest_tolerance", 0.01))
        if min(self.lift, self.grasp_distance, self.upright_tilt, self.rest_tolerance) <= 0:
            raise ConfigError("pouring: lift, grasp_distance, upright_tilt and rest_tolerance must be positive")
        if self.rest_tolerance >= self.lift:
            raise ConfigError("pouring: rest_tolerance must be below lift")
        scenes = config.get("scenes", {})
        if body not in scenes:
            raise ConfigError(f"pouring: no scene for embodiment {body!r} (scenes: {sorted(scenes)})")
        where = f"scenes.{body}"
        self.areas = tuple(
            Area.from_dict(a, f"{where}.areas[{i}]") for i, a in enumerate(scenes[body].get("areas", []))
        )
        if len(self.areas) != 2:
            raise ConfigError(f"{where}.areas: needs 2 areas (right hand's, left hand's), got {len(self.areas)}")
        self.fixtures = tuple(
            fixture_from_dict(raw, f"{where}.fixtures[{i}]") for i, raw in enumerate(scenes[body].get("fixtures", []))
        )

    def fitting_balls(self, first: Item, second: Item) -> list[Item]:
        """The set's balls that fit both cups (:meth:`Cavity.fits`), in the set's order."""
        return [b for b in self.balls if all(self.cavities[c.name].fits(b.radius) for c in (first, second))]

    @property
    def items(self) -> tuple[Item, ...]:
        return (*self.cups, *self.balls)

    def objects(self) -> tuple[ObjectSpec, ...]:
        parked = tuple(item.spec(tuple(park_pose(i, item)[:3])) for i, item in enumerate(self.items))
        return (*self.fixtures, *parked)

    def sample_episode(self, seed: int) -> EpisodePlan:
        """Two cups (one per hand's area) and a ball that fits both, resting on the bottom of the source cup;
        targets ``right`` / ``left`` (the hands' cups), ``source``, ``receiver`` and ``ball``."""
        rng = np.random.default_rng(seed)
        cups = [self.cups[i] for i in rng.choice(len(self.cups), size=2, replace=False)]
        fitting = self.fitting_balls(*cups)
        ball = fitting[int(rng.integers(len(fitting)))]
        xy = sample_positions(rng, [cup.radius for cup in cups], list(self.areas))
        poses = {item.name: park_pose(i, item) for i, item in enumerate(self.items)}
        for cup, (x, y), area in zip(cups, xy, self.areas, strict=True):
            poses[cup.name] = np.array([x, y, area.z + cup.half_height, 0.0, 0.0, 0.0])
        source, receiver = (cups[0], cups[1]) if rng.random() < 0.5 else (cups[1], cups[0])
        floor = poses[source.name][2] + self.cavities[source.name].floor_z
        poses[ball.name] = np.array([*poses[source.name][:2], floor + ball.radius, 0.0, 0.0, 0.0])
        targets = {"right": cups[0], "left": cups[1], "source": source, "receiver": receiver, "ball": ball}
        return EpisodePlan(seed=seed, object_poses=poses, targets=targets)

    def ball_in(self, env: H2LEnv, cup: Item, ball: Item) -> bool:
        """Whether the centre of ``ball`` is inside the cavity of ``cup`` (see :class:`Cavity`)."""
        local = body_rotation(env, cup.name).T @ (body_position(env, ball.name) - body_position(env, cup.name))
        return self.cavities[cup.name].contains(local)

    def conditions(self, env: H2LEnv, plan: EpisodePlan) -> tuple[dict[str, bool], dict[str, str]]:
        targets = plan.targets
        held, placed, why = True, True, {}
        for hand, cup, lifted, gap in _cup_states(env, plan):
            tilt = float(geometry.tilt(body_rotation(env, cup.name)))
            if not (lifted >= self.lift and gap <= self.grasp_distance):
                held = False
                why["pick_up"] = f"{cup.name} lifted {lifted * 100:.1f} cm, {gap * 100:.1f} cm from hand"
            if not (abs(lifted) <= self.rest_tolerance and tilt <= self.upright_tilt):
                placed = False
                why["place"] = f"{cup.name} {lifted * 100:+.1f} cm from rest, tilted {np.degrees(tilt):.0f} deg"
            elif gap <= self.grasp_distance:
                placed = False
                why["place"] = f"{cup.name} still in the {hand} hand ({gap * 100:.1f} cm)"
        ball, source, receiver = targets["ball"], targets["source"], targets["receiver"]
        poured = self.ball_in(env, receiver, ball) and not self.ball_in(env, source, ball)
        where = np.round(body_position(env, ball.name), 3).tolist()
        why["pour"] = f"{ball.name} at {where}, not in {receiver.name}"
        if placed and not poured:
            placed, why["place"] = False, f"{ball.name} left {receiver.name}"
        return {"pick_up": held, "pour": poured, "place": placed}, why

    def lost(self, env: H2LEnv, plan: EpisodePlan) -> str | None:
        """A cup out of its hand, or the ball out of both cups, more than ``FALLEN_M`` below where it rested has
        fallen off the table."""
        targets = plan.targets
        for _, cup, lifted, gap in _cup_states(env, plan):
            if -lifted > FALLEN_M and gap > self.grasp_distance:
                return f"{cup.name} fell {-lifted * 100:.1f} cm off the table"
        ball = targets["ball"]
        drop = plan.object_poses[ball.name][2] - body_position(env, ball.name)[2]
        if drop > FALLEN_M and not any(self.ball_in(env, targets[hand], ball) for hand in HANDS):
            return f"{ball.name} fell {drop * 100:.1f} cm, out of both cups"
        return None


def _cup_states(env: H2LEnv, plan: EpisodePlan) -> Iterator[tuple[str, Item, float, float]]:
    """Per hand: the hand, its cup, the cup's height above its resting height and its distance from the hand's
    grasp point (m)."""
    for hand in HANDS:
        cup = plan.targets[hand]
        position = body_position(env, cup.name)
        lifted = float(position[2] - plan.object_poses[cup.name][2])
        yield hand, cup, lifted, float(np.linalg.norm(position - grasp_point(env, hand)))
