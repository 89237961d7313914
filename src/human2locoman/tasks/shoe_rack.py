"""Shoe rack organisation (paper Sec. IV-A, SO-Uni / SO-Bi): push and tap shoes into line on a rack's levels.

The rack stands in front of the embodiment, its front edge at ``front_x``; a shoe is *in line* when it
lies straight (yaw 0, its length along x) with its centre ``line_inset + half length`` behind the front
edge. Shoes are boxes; the config lists pairs (``<pair>_left`` / ``<pair>_right`` bodies).

* Unimanual: one shoe of a pair on a higher level, sticking out and turned; its partner on a lower level,
  slightly out of line. Substeps: ``push`` (the high shoe at most ``push_distance`` out of line),
  ``tap_high`` (it is in line), ``transfer`` (the hand's grasp point less than ``transfer_height`` above
  the lower level, in front of the rack), ``tap_low`` (the low shoe in line). The right-hand layout is
  given (the high shoe's footprint within the lateral range ``y``, the low one's within ``y_low``, default
  ``y``); the left mirrors it, rack included.
* Bimanual: a pair side by side on one level, one shoe in line, the other sticking out. Substeps: ``push``
  (its front at most ``push_distance`` out of line with its partner's), ``tap`` (it is in line with its
  partner).

"In line" means within ``align_distance`` along x and ``align_yaw`` in yaw of the target.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from human2locoman import geometry
from human2locoman.errors import ConfigError
from human2locoman.sim.scene import ObjectSpec, object_body_name
from human2locoman.tasks.base import (
    FALLEN_M,
    PLACEMENT_TRIES,
    EpisodePlan,
    Item,
    Task,
    body_position,
    chosen,
    grasp_point,
    park_pose,
)

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv


def body_rotation(env: H2LEnv, name: str) -> np.ndarray:
    """``(3, 3)`` world rotation of task object ``name``."""
    return np.array(env.data.xmat[env.model.body(object_body_name(name)).id]).reshape(3, 3)


def body_yaw(env: H2LEnv, name: str) -> float:
    """World yaw (rad) of task object ``name``."""
    return float(geometry.matrix_to_rpy(body_rotation(env, name))[2])


def footprint_extents(item: Item, yaw: float) -> np.ndarray:
    """``(2,)`` half extents along world x and y of the axis-aligned box around ``item``'s footprint at ``yaw``."""
    if item.shape != "box":
        return np.full(2, item.radius)
    c, s = abs(np.cos(yaw)), abs(np.sin(yaw))
    hx, hy = item.size[0], item.size[1]
    return np.array([hx * c + hy * s, hx * s + hy * c])


def _pair(value: Any, where: str) -> tuple[float, float]:
    try:
        low, high = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: expected [low, high], got {value!r}") from None
    if not (np.isfinite(low) and np.isfinite(high) and low <= high):
        raise ConfigError(f"{where}: expected finite low <= high, got {value!r}")
    return low, high


@dataclass(frozen=True)
class Rack:
    """An open shelf unit: shelves with tops at ``levels`` (m), ``depth`` along x from ``front_x``,
    ``half_width`` along y about ``center_y``, and two side panels from the floor to the top shelf."""

    front_x: float
    center_y: float
    half_width: float
    depth: float
    levels: tuple[float, ...]
    thickness: float = 0.012
    rgba: tuple[float, float, float, float] = (0.55, 0.42, 0.3, 1.0)

    def __post_init__(self) -> None:
        if self.half_width <= 0 or self.depth <= 0 or self.thickness <= 0:
            raise ConfigError(f"rack half_width, depth and thickness must be positive, got {self}")
        if not self.levels or any(
            b - a <= self.thickness for a, b in zip(self.levels[:-1], self.levels[1:], strict=True)
        ):
            raise ConfigError(f"rack levels must increase by more than the shelf thickness, got {self.levels}")
        if self.levels[0] < self.thickness:
            raise ConfigError(f"rack: the lowest level must be at least one shelf thickness high, got {self.levels}")

    @classmethod
    def from_dict(cls, raw: dict[str, Any], where: str) -> Rack:
        try:
            return cls(
                front_x=float(raw["front_x"]),
                center_y=float(raw.get("center_y", 0.0)),
                half_width=float(raw["half_width"]),
                depth=float(raw["depth"]),
                levels=tuple(float(z) for z in raw["levels"]),
                thickness=float(raw.get("thickness", 0.012)),
            )
        except KeyError as missing:
            raise ConfigError(f"{where}: missing key {missing}") from None
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: {exc}") from None

    def level(self, index: int, where: str) -> float:
        if not 0 <= index < len(self.levels):
            raise ConfigError(f"{where}: level {index} is not one of the rack's {len(self.levels)} levels")
        return self.levels[index]

    def fixtures(self) -> tuple[ObjectSpec, ...]:
        """The shelves and the side panels, fixed."""
        t, cx = self.thickness, self.front_x + self.depth / 2.0
        parts = [
            (f"rack_shelf{i}", (self.depth / 2.0, self.half_width, t / 2.0), (cx, self.center_y, z - t / 2.0))
            for i, z in enumerate(self.levels)
        ]
        top = self.levels[-1]
        parts += [
            (
                f"rack_side{s:+d}",
                (self.depth / 2.0, t / 2.0, top / 2.0),
                (cx, self.center_y + s * self.side_y, top / 2.0),
            )
            for s in (-1, 1)
        ]
        return tuple(ObjectSpec(name, "box", size, pos, rgba=self.rgba, fixed=True) for name, size, pos in parts)

    @property
    def side_y(self) -> float:
        """Offset (m) of the side panels' centres from ``center_y``."""
        return self.half_width + self.thickness / 2.0


@dataclass(frozen=True)
class Alignment:
    """Tolerances: in line within ``distance`` (m) and ``yaw`` (rad); pushed when at most ``push`` (m) out."""

    distance: float = 0.015
    yaw: float = 0.14
    push: float = 0.03

    def __post_init__(self) -> None:
        if not (0 < self.distance <= self.push and self.yaw > 0):
            raise ConfigError(f"shoe_rack: need 0 < align_distance <= push_distance and align_yaw > 0, got {self}")

    def in_line(self, x: float, yaw: float, target_x: float, target_yaw: float = 0.0) -> bool:
        return abs(x - target_x) <= self.distance and abs(float(geometry.wrap_angle(yaw - target_yaw))) <= self.yaw


class ShoeRack(Task):
    """Shoe rack organisation for ``body`` in ``mode`` with the shoe pairs of ``object_set``."""

    name = "shoe_rack"

    def __init__(self, config: dict[str, Any], body: str, mode: str, object_set: str) -> None:
        super().__init__(body, mode, object_set)
        self.config = config
        self.substeps = ("push", "tap") if mode == "bimanual" else ("push", "tap_high", "transfer", "tap_low")
        pairs = {str(raw.get("name")): raw for raw in config.get("shoes", [])}
        sets = config.get("sets", {})
        if object_set not in sets:
            raise ConfigError(f"shoe_rack: unknown object set {object_set!r} (known: {sorted(sets)})")
        named = chosen(pairs, sets[object_set], f"shoe_rack: sets.{object_set}")
        self.pairs = tuple(_shoe_pair(raw, f"shoes[{raw.get('name')}]") for raw in named)
        self.alignment = Alignment(
            float(config.get("align_distance", 0.015)),
            float(config.get("align_yaw", 0.14)),
            float(config.get("push_distance", 0.03)),
        )
        self.out_range = _pair(config.get("out_range", (0.05, 0.08)), "out_range")
        self.tap_out_range = _pair(config.get("tap_out_range", (0.02, 0.035)), "tap_out_range")
        self.yaw_range = _pair(config.get("yaw_range", (0.15, 0.35)), "yaw_range")
        self.line_inset = float(config.get("line_inset", 0.02))
        self.transfer_height = float(config.get("transfer_height", 0.08))
        if self.out_range[0] <= self.alignment.push or self.tap_out_range[0] <= self.alignment.distance:
            raise ConfigError(
                "shoe_rack: out_range must start beyond push_distance, tap_out_range beyond align_distance"
            )
        if self.yaw_range[0] <= self.alignment.yaw:
            raise ConfigError("shoe_rack: yaw_range must start beyond align_yaw")
        self._layout(config, body, mode)

    def _layout(self, config: dict[str, Any], body: str, mode: str) -> None:
        scenes = config.get("scenes", {})
        if body not in scenes:
            raise ConfigError(f"shoe_rack: no scene for embodiment {body!r} (scenes: {sorted(scenes)})")
        key = "bimanual" if mode == "bimanual" else "unimanual"
        if key not in scenes[body]:
            raise ConfigError(f"shoe_rack: scenes.{body} has no {key} layout")
        where = f"scenes.{body}.{key}"
        layout = scenes[body][key]
        self.rack = Rack.from_dict(layout.get("rack", {}), f"{where}.rack")
        y_range = _pair(layout.get("y", (-self.rack.half_width, self.rack.half_width)), f"{where}.y")
        self.levels: tuple[float, ...]
        self.y_ranges: tuple[tuple[float, float], ...]
        if mode == "bimanual":
            self.levels = (self.rack.level(int(layout.get("level", -1)), f"{where}.level"),)
            self.y_ranges = (y_range,)
        else:
            high = self.rack.level(int(layout.get("high", -1)), f"{where}.high")
            low = self.rack.level(int(layout.get("low", -1)), f"{where}.low")
            if low >= high:
                raise ConfigError(f"{where}: the low level must be below the high one")
            self.levels = (high, low)
            self.y_ranges = (y_range, _pair(layout.get("y_low", y_range), f"{where}.y_low"))
        if mode == "unimanual-left":
            self.rack = replace(self.rack, center_y=-self.rack.center_y)
            self.y_ranges = tuple((-high_y, -low_y) for low_y, high_y in self.y_ranges)

    @property
    def shoes(self) -> tuple[Item, ...]:
        return tuple(shoe for pair in self.pairs for shoe in pair)

    def line_x(self, shoe: Item) -> float:
        """World x of a shoe's centre when it is in line."""
        return self.rack.front_x + self.line_inset + shoe.size[0]

    def objects(self) -> tuple[ObjectSpec, ...]:
        shoes = tuple(shoe.spec(tuple(park_pose(i, shoe)[:3])) for i, shoe in enumerate(self.shoes))
        return (*self.rack.fixtures(), *shoes)

    def sample_episode(self, seed: int) -> EpisodePlan:
        """A pair drawn from the set, placed on the mode's level(s); targets ``shoes`` in substep order
        (unimanual: high, low; bimanual: to push, its partner) and the in-line ``line_x`` of each."""
        rng = np.random.default_rng(seed)
        pair = self.pairs[int(rng.integers(len(self.pairs)))]
        poses = {shoe.name: park_pose(i, shoe) for i, shoe in enumerate(self.shoes)}
        ys: tuple[float, ...]
        levels: tuple[float, ...]
        if self.mode == "bimanual":
            order = pair if rng.random() < 0.5 else pair[::-1]
            outs = (rng.uniform(*self.out_range), 0.0)
            yaws = (self._turn(rng), 0.0)
            ys = self._side_by_side(rng, order, yaws)
            levels = (self.levels[0], self.levels[0])
        else:
            order = pair
            outs = (rng.uniform(*self.out_range), rng.uniform(*self.tap_out_range))
            yaws = (self._turn(rng), self._turn(rng))
            ys = tuple(
                self._lateral(rng, shoe, yaw, y_range)
                for shoe, yaw, y_range in zip(order, yaws, self.y_ranges, strict=True)
            )
            levels = self.levels
        for shoe, out, yaw, y, z in zip(order, outs, yaws, ys, levels, strict=True):
            poses[shoe.name] = np.array([self.line_x(shoe) - out, y, z + shoe.half_height, 0.0, 0.0, yaw])
        targets = {"shoes": tuple(order), "line_x": tuple(self.line_x(s) for s in order)}
        return EpisodePlan(seed=seed, object_poses=poses, targets=targets)

    def _turn(self, rng: np.random.Generator) -> float:
        return float(rng.choice((-1.0, 1.0)) * rng.uniform(*self.yaw_range))

    def _lateral(self, rng: np.random.Generator, shoe: Item, yaw: float, y_range: tuple[float, float]) -> float:
        """A centre y that keeps the footprint of ``shoe`` at ``yaw`` inside ``y_range``."""
        ey = footprint_extents(shoe, yaw)[1]
        low, high = y_range[0] + ey, y_range[1] - ey
        if low > high:
            raise ConfigError(f"shoe_rack: shoe {shoe.name} does not fit in y range {y_range}")
        return float(rng.uniform(low, high))

    def _side_by_side(
        self, rng: np.random.Generator, shoes: tuple[Item, ...], yaws: tuple[float, ...]
    ) -> tuple[float, ...]:
        """Lateral positions whose footprints (at ``yaws``) keep at least 2 cm apart."""
        extents = [footprint_extents(s, yaw)[1] for s, yaw in zip(shoes, yaws, strict=True)]
        for _ in range(PLACEMENT_TRIES):
            ys = tuple(self._lateral(rng, s, yaw, self.y_ranges[0]) for s, yaw in zip(shoes, yaws, strict=True))
            if abs(ys[0] - ys[1]) >= extents[0] + extents[1] + 0.02:
                return ys
        raise ConfigError(f"shoe_rack: no room for two shoes side by side in y range {self.y_ranges[0]}")

    def conditions(self, env: H2LEnv, plan: EpisodePlan) -> tuple[dict[str, bool], dict[str, str]]:
        shoes, lines = plan.targets["shoes"], plan.targets["line_x"]
        xs = [float(body_position(env, s.name)[0]) for s in shoes]
        yaws = [body_yaw(env, s.name) for s in shoes]
        if self.mode == "bimanual":
            return self._bimanual(shoes, xs, yaws)
        first, second = shoes
        out = lines[0] - xs[0]
        hand = grasp_point(env, self.mode.removeprefix("unimanual-"))
        at_low = (
            self.levels[1] < hand[2] < self.levels[1] + self.transfer_height and hand[0] >= self.rack.front_x - 0.06
        )
        conditions = {
            "push": out <= self.alignment.push,
            "tap_high": self.alignment.in_line(xs[0], yaws[0], lines[0]),
            "transfer": bool(at_low),
            "tap_low": self.alignment.in_line(xs[1], yaws[1], lines[1]),
        }
        why = {
            "push": f"{first.name} still {out * 100:.1f} cm out of line",
            "tap_high": _misalignment(first.name, xs[0] - lines[0], yaws[0]),
            "transfer": f"hand at {np.round(hand, 3).tolist()}, not at the lower level",
            "tap_low": _misalignment(second.name, xs[1] - lines[1], yaws[1]),
        }
        return conditions, why

    def lost(self, env: H2LEnv, plan: EpisodePlan) -> str | None:
        """A shoe more than ``FALLEN_M`` below where it rested has fallen off its level (shoes are pushed and
        tapped, never lifted)."""
        for shoe in plan.targets["shoes"]:
            drop = plan.object_poses[shoe.name][2] - body_position(env, shoe.name)[2]
            if drop > FALLEN_M:
                return f"{shoe.name} fell {drop * 100:.1f} cm off its level"
        return None

    def _bimanual(
        self, shoes: tuple[Item, ...], xs: list[float], yaws: list[float]
    ) -> tuple[dict[str, bool], dict[str, str]]:
        out = xs[1] - xs[0] + shoes[0].size[0] - shoes[1].size[0]
        conditions = {
            "push": out <= self.alignment.push,
            "tap": self.alignment.in_line(xs[0] + shoes[1].size[0] - shoes[0].size[0], yaws[0], xs[1], yaws[1]),
        }
        why = {
            "push": f"{shoes[0].name} still {out * 100:.1f} cm out of line with its partner",
            "tap": _misalignment(shoes[0].name, -out, yaws[0] - yaws[1]),
        }
        return conditions, why


def _misalignment(name: str, offset: float, yaw: float) -> str:
    return f"{name} {offset * 100:+.1f} cm from its line, turned {np.degrees(float(geometry.wrap_angle(yaw))):.0f} deg"


def _shoe_pair(raw: dict[str, Any], where: str) -> tuple[Item, Item]:
    """The left and right shoe of a pair entry (``name``, box ``size``, ``rgba``, optional ``mass``, ``friction``)."""
    if raw.get("shape", "box") != "box":
        raise ConfigError(f"{where}: shoes are boxes")
    fields = {k: v for k, v in raw.items() if k != "name"}
    name = str(raw.get("name"))
    return (
        Item.from_dict({"name": f"{name}_left", "shape": "box", **fields}, where),
        Item.from_dict({"name": f"{name}_right", "shape": "box", **fields}, where),
    )
