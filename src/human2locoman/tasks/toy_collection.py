"""Toy collection (paper Sec. IV-A, TC-Uni / TC-Bi): pick a toy up from a rectangle and release it into a basket.

Unimanual: one toy in one rectangle beside the basket (the config gives the right-hand layout; the left
one is its mirror image). Bimanual: one toy in each of two rectangles either side of the basket, one per
hand. Substeps: ``grasp`` (every toy has been held: lifted ``grasp_lift`` above its resting height within
``grasp_distance`` of its hand's grasp point) and ``release`` (every toy inside the basket, let go); with two
toys each is a part that may happen at its own time.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from human2locoman.contract import active_hands, check_mode
from human2locoman.errors import ConfigError
from human2locoman.sim.scene import ObjectSpec
from human2locoman.tasks.base import (
    FALLEN_M,
    Area,
    EpisodePlan,
    Item,
    Task,
    body_position,
    chosen,
    config_floats,
    fixture_from_dict,
    grasp_point,
    park_pose,
    sample_positions,
)

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv


@dataclass(frozen=True)
class Basket:
    """An open box on a surface: inner ``half`` extents, floor top at ``z``, walls ``height`` above it."""

    center: tuple[float, float]
    half: tuple[float, float]
    z: float
    height: float
    wall: float = 0.006
    rgba: tuple[float, float, float, float] = (0.45, 0.3, 0.18, 1.0)

    def __post_init__(self) -> None:
        if min(self.half) <= 0 or self.height <= 0 or self.wall <= 0:
            raise ConfigError(f"basket half, height and wall must be positive, got {self}")

    @classmethod
    def from_dict(cls, raw: dict[str, Any], where: str) -> Basket:
        area = Area.from_dict(raw, where)
        try:
            return cls(area.center, area.half, area.z, float(raw["height"]), float(raw.get("wall", 0.006)))
        except KeyError as missing:
            raise ConfigError(f"{where}: missing key {missing}") from None

    def mirrored(self) -> Basket:
        return Basket((self.center[0], -self.center[1]), self.half, self.z, self.height, self.wall, self.rgba)

    def fixtures(self) -> tuple[ObjectSpec, ...]:
        """Floor and four walls, fixed."""
        (cx, cy), (hx, hy), w, h = self.center, self.half, self.wall, self.height
        top = self.z + h / 2.0
        parts = [("floor", (hx + w, hy + w, w / 2.0), (cx, cy, self.z - w / 2.0))]
        parts += [(f"wall_x{s:+d}", (w / 2.0, hy + w, h / 2.0), (cx + s * (hx + w / 2.0), cy, top)) for s in (-1, 1)]
        parts += [(f"wall_y{s:+d}", (hx, w / 2.0, h / 2.0), (cx, cy + s * (hy + w / 2.0), top)) for s in (-1, 1)]
        return tuple(
            ObjectSpec(f"basket_{name}", "box", size, pos, rgba=self.rgba, fixed=True) for name, size, pos in parts
        )

    def contains(self, point: np.ndarray) -> bool:
        """True when ``point (3,)`` is within the inner walls and below the rim."""
        inside = np.all(np.abs(np.asarray(point[:2]) - self.center) <= self.half)
        return bool(inside and self.z - 0.01 <= point[2] <= self.z + self.height)

    def over(self, point: np.ndarray) -> bool:
        """True when ``point (3,)`` is above the basket's outer footprint, walls included, at any height."""
        return bool(np.all(np.abs(np.asarray(point[:2]) - self.center) <= np.asarray(self.half) + self.wall))

    def drop_point(self) -> np.ndarray:
        """``(3,)`` the centre of the opening at rim height."""
        return np.array([*self.center, self.z + self.height])


@dataclass(frozen=True)
class Layout:
    """Where toys go and where the basket stands, for one embodiment and mode; ``areas`` in hand order, toy
    ``yaw`` range (rad)."""

    areas: tuple[Area, ...]
    basket: Basket
    fixtures: tuple[ObjectSpec, ...]
    yaw: tuple[float, float] = (-np.pi / 2, np.pi / 2)


class ToyCollection(Task):
    """Toy collection for ``body`` in ``mode`` with the toys of ``object_set`` (``robot`` | ``human`` | ``ood``)."""

    name = "toy_collection"
    substeps = ("grasp", "release")

    def __init__(self, config: dict[str, Any], body: str, mode: str, object_set: str) -> None:
        super().__init__(body, mode, object_set)
        self.config = config
        toys = {t.name: t for t in (Item.from_dict(raw, f"toys[{i}]") for i, raw in enumerate(config.get("toys", [])))}
        sets = config.get("sets", {})
        if object_set not in sets:
            raise ConfigError(f"toy_collection: unknown object set {object_set!r} (known: {sorted(sets)})")
        self.hands = active_hands(check_mode(mode))
        self.toys = chosen(toys, sets[object_set], f"toy_collection: sets.{object_set}", len(self.hands))
        self.grasp_lift, self.grasp_distance = config_floats(
            (config.get("grasp_lift", 0.03), config.get("grasp_distance", 0.06)), 2, "grasp_lift, grasp_distance"
        )
        if self.grasp_lift <= 0 or self.grasp_distance <= 0:
            raise ConfigError(f"toy_collection: grasp_lift and grasp_distance must be positive, got {self.grasp_lift}")
        self.layout = self._layout(config, body, mode)

    @staticmethod
    def _layout(config: dict[str, Any], body: str, mode: str) -> Layout:
        scenes = config.get("scenes", {})
        if body not in scenes:
            raise ConfigError(f"toy_collection: no scene for embodiment {body!r} (scenes: {sorted(scenes)})")
        scene = scenes[body]
        key = "bimanual" if mode == "bimanual" else "unimanual"
        if key not in scene:
            raise ConfigError(f"toy_collection: scenes.{body} has no {key} layout")
        where = f"scenes.{body}.{key}"
        areas = tuple(Area.from_dict(a, f"{where}.areas[{i}]") for i, a in enumerate(scene[key].get("areas", [])))
        basket = Basket.from_dict(scene[key].get("basket", {}), f"{where}.basket")
        if len(areas) != (2 if mode == "bimanual" else 1):
            raise ConfigError(f"{where}.areas: needs {2 if mode == 'bimanual' else 1} area(s), got {len(areas)}")
        if mode == "unimanual-left":
            areas, basket = tuple(a.mirrored() for a in areas), basket.mirrored()
        entries = [(f"scenes.{body}.fixtures", raw) for raw in scene.get("fixtures", [])]
        entries += [(f"{where}.fixtures", raw) for raw in scene[key].get("fixtures", [])]
        fixtures = tuple(fixture_from_dict(raw, f"{at}[{raw.get('name', '?')}]") for at, raw in entries)
        if mode == "unimanual-left":
            fixtures = tuple(_mirrored(f) for f in fixtures)
        lo, hi = config_floats(scene[key].get("yaw", (-np.pi / 2, np.pi / 2)), 2, f"{where}.yaw")
        if not lo <= hi:
            raise ConfigError(f"{where}.yaw: needs [low, high] with low <= high, got {[lo, hi]}")
        if mode == "unimanual-left":
            lo, hi = -hi, -lo
        return Layout(areas, basket, fixtures, (lo, hi))

    def objects(self) -> tuple[ObjectSpec, ...]:
        toys = tuple(toy.spec(tuple(park_pose(i, toy)[:3])) for i, toy in enumerate(self.toys))
        return (*self.layout.fixtures, *self.layout.basket.fixtures(), *toys)

    def sample_episode(self, seed: int) -> EpisodePlan:
        """One toy per active hand, drawn from the set, at a random spot and yaw of that hand's area."""
        rng = np.random.default_rng(seed)
        chosen = rng.choice(len(self.toys), size=len(self.hands), replace=False)
        toys = [self.toys[i] for i in chosen]
        xy = sample_positions(rng, [t.radius for t in toys], list(self.layout.areas))
        poses = {toy.name: park_pose(i, toy) for i, toy in enumerate(self.toys)}
        targets: dict[str, Any] = {}
        for hand, toy, (x, y), area in zip(self.hands, toys, xy, self.layout.areas, strict=True):
            yaw = float(rng.uniform(*self.layout.yaw))
            poses[toy.name] = np.array([x, y, area.z + toy.half_height, 0.0, 0.0, yaw])
            targets[hand] = toy
        return EpisodePlan(seed=seed, object_poses=poses, targets=targets)

    def conditions(self, env: H2LEnv, plan: EpisodePlan) -> tuple[dict[str, Any], dict[str, str]]:
        """Per toy (a part of each substep): held now, and in the basket and let go now."""
        grasped, released, why = {}, {}, {}
        for hand, toy, position, lifted, gap in _toy_states(env, plan):
            in_basket = self.layout.basket.contains(position)
            grasped[toy.name] = bool(lifted >= self.grasp_lift and gap <= self.grasp_distance)
            released[toy.name] = bool(in_basket and gap > self.grasp_distance)
            if not grasped[toy.name]:
                why["grasp"] = f"{toy.name} lifted {lifted * 100:.1f} cm, {gap * 100:.1f} cm from the {hand} hand"
            if not released[toy.name]:
                where = "in the basket" if in_basket else "outside the basket"
                why["release"] = f"{toy.name} {where} at {np.round(position, 3).tolist()}, {gap * 100:.1f} cm from hand"
        return {"grasp": grasped, "release": released}, why

    def lost(self, env: H2LEnv, plan: EpisodePlan) -> str | None:
        """A toy more than ``FALLEN_M`` below its resting height, not over the basket and not in its hand has
        fallen to the floor, out of every demonstration's reach."""
        for _, toy, position, lifted, gap in _toy_states(env, plan):
            held = gap <= self.grasp_distance
            if -lifted > FALLEN_M and not held and not self.layout.basket.over(position):
                return f"{toy.name} fell {-lifted * 100:.1f} cm off its support, outside the basket"
        return None


def _toy_states(env: H2LEnv, plan: EpisodePlan) -> Iterator[tuple[str, Item, np.ndarray, float, float]]:
    """Per target toy: its hand, the toy, its ``(3,)`` position, its height above its resting height and its
    distance from its hand's grasp point (m)."""
    for hand, toy in plan.targets.items():
        position = body_position(env, toy.name)
        lifted = float(position[2] - plan.object_poses[toy.name][2])
        yield hand, toy, position, lifted, float(np.linalg.norm(position - grasp_point(env, hand)))


def _mirrored(spec: ObjectSpec) -> ObjectSpec:
    """``spec`` reflected across the xz plane (right <-> left)."""
    x, y, z = spec.pos
    r, p, yaw = spec.rpy
    return replace(spec, pos=(x, -y, z), rpy=(-r, p, -yaw))
