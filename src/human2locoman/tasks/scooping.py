"""Scooping (paper Sec. IV-A, Scoop-Uni): grasp a shovel, scoop litter from a box, tilt, dump into a bin, put back.

Unimanual. A shovel of the set lies in its rest area; one litter clump of the set lies at a random spot
and yaw inside the litter box (within the scene's ``litter_area`` when given; the box's walls and floor
have the scene's ``litter_box.friction``, default 1). A shovel is a compound
object whose first part is its blade, a flat box (a single box shovel is all blade); the clump is a small
primitive. The config gives the right hand's layout; the left mirrors it.

Substeps: ``grasp`` (the shovel lifted ``lift`` above its rest height within ``grasp_distance`` of the
hand's grasp point), ``scoop`` (the clump lies on the blade's top face, lifted ``lift`` above its rest
height), ``tilt`` (the shovel tilted at least ``tilt_angle`` with its blade's centre over the bin), ``dump``
(the clump in the bin), ``place_back`` (the shovel in its rest area, flat within ``flat_tilt``, at its rest
height within ``rest_tolerance`` (so resting, not held up), the clump still in the bin).
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from human2locoman import geometry
from human2locoman.errors import ConfigError
from human2locoman.sim.scene import GeomPart, ObjectSpec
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
from human2locoman.tasks.shoe_rack import body_rotation, footprint_extents
from human2locoman.tasks.toy_collection import Basket

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv

ON_BLADE_MARGIN_M = 0.01
"""Slack (m) above the clump's height over the blade that still counts as on the shovel."""
OVER_BIN_MARGIN_M = 0.02


def blade(shovel: Item) -> GeomPart:
    """The blade of ``shovel``: its first part, or the whole box of a single-box shovel."""
    return shovel.parts[0] if shovel.parts else GeomPart("box", shovel.size)


def _mirror_y(spec: ObjectSpec) -> ObjectSpec:
    x, y, z = spec.pos
    r, p, yaw = spec.rpy
    return replace(spec, pos=(x, -y, z), rpy=(-r, p, -yaw))


def _named(specs: tuple[ObjectSpec, ...], prefix: str) -> tuple[ObjectSpec, ...]:
    """A basket's fixtures renamed ``<prefix>_...`` (two baskets in one scene)."""
    return tuple(replace(spec, name=spec.name.replace("basket", prefix, 1)) for spec in specs)


def _items(config: dict[str, Any], key: str) -> dict[str, Item]:
    return {
        item.name: item for item in (Item.from_dict(raw, f"{key}[{i}]") for i, raw in enumerate(config.get(key, [])))
    }


class Scooping(Task):
    """Unimanual scooping for ``body`` in ``mode`` with the shovels and litter of ``object_set``."""

    name = "scooping"
    substeps = ("grasp", "scoop", "tilt", "dump", "place_back")

    def __init__(self, config: dict[str, Any], body: str, mode: str, object_set: str) -> None:
        super().__init__(body, mode, object_set)
        if mode not in ("unimanual-right", "unimanual-left"):
            raise ConfigError(f"scooping is a unimanual task, got mode {mode!r}")
        self.config = config
        self.hand = mode.removeprefix("unimanual-")
        sets = config.get("sets", {})
        if object_set not in sets:
            raise ConfigError(f"scooping: unknown object set {object_set!r} (known: {sorted(sets)})")
        picked = sets[object_set] or {}
        self.shovels = chosen(_items(config, "shovels"), picked.get("shovels"), f"scooping: sets.{object_set}.shovels")
        self.litter = chosen(_items(config, "litter"), picked.get("litter"), f"scooping: sets.{object_set}.litter")
        if any(s.shape != "box" or blade(s).shape != "box" for s in self.shovels):
            raise ConfigError("scooping: a shovel's envelope and its blade (its first part) are boxes")
        self.lift = float(config.get("lift", 0.02))
        self.grasp_distance = float(config.get("grasp_distance", 0.11))
        self.tilt_angle = float(config.get("tilt_angle", 0.6))
        self.flat_tilt = float(config.get("flat_tilt", 0.2))
        self.rest_tolerance = float(config.get("rest_tolerance", 0.01))
        self.yaw_range = float(config.get("yaw_range", 0.3))
        if min(self.lift, self.grasp_distance, self.tilt_angle, self.flat_tilt, self.rest_tolerance) <= 0:
            raise ConfigError("scooping: lift, grasp_distance, tilt_angle, flat_tilt, rest_tolerance must be positive")
        if self.flat_tilt >= self.tilt_angle or self.rest_tolerance >= self.lift:
            raise ConfigError("scooping: flat_tilt must be below tilt_angle and rest_tolerance below lift")
        self._layout(config.get("scenes", {}), body, mode == "unimanual-left")

    def _layout(self, scenes: dict[str, Any], body: str, mirror: bool) -> None:
        if body not in scenes:
            raise ConfigError(f"scooping: no scene for embodiment {body!r} (scenes: {sorted(scenes)})")
        scene, where = scenes[body], f"scenes.{body}"
        self.litter_box = Basket.from_dict(scene.get("litter_box", {}), f"{where}.litter_box")
        box_friction = float(scene.get("litter_box", {}).get("friction", 1.0))
        if not box_friction >= 0:
            raise ConfigError(f"{where}.litter_box.friction: must be >= 0, got {box_friction}")
        self.bin = Basket.from_dict(scene.get("bin", {}), f"{where}.bin")
        self.shovel_area = Area.from_dict(scene.get("shovel_area", {}), f"{where}.shovel_area")
        box = Area(self.litter_box.center, self.litter_box.half, self.litter_box.z)
        self.litter_area = box
        if "litter_area" in scene:
            self.litter_area = replace(Area.from_dict(scene["litter_area"], f"{where}.litter_area"), z=box.z)
            if not (
                box.contains(np.asarray(self.litter_area.center))
                and np.all(np.asarray(self.litter_area.half) <= box.half)
            ):
                raise ConfigError(f"{where}.litter_area: must lie inside the litter box")
        self.shovel_yaw = float(scene.get("shovel_yaw", 0.0))
        fixtures = tuple(
            fixture_from_dict(raw, f"{where}.fixtures[{i}]") for i, raw in enumerate(scene.get("fixtures", []))
        )
        if mirror:
            self.litter_box, self.bin = self.litter_box.mirrored(), self.bin.mirrored()
            self.shovel_area, self.shovel_yaw = self.shovel_area.mirrored(), -self.shovel_yaw
            self.litter_area = self.litter_area.mirrored()
            fixtures = tuple(_mirror_y(f) for f in fixtures)
        self.fixtures = (
            *fixtures,
            *(replace(spec, friction=box_friction) for spec in _named(self.litter_box.fixtures(), "litter_box")),
            *_named(self.bin.fixtures(), "bin"),
        )

    @property
    def items(self) -> tuple[Item, ...]:
        return (*self.shovels, *self.litter)

    def objects(self) -> tuple[ObjectSpec, ...]:
        parked = tuple(item.spec(tuple(park_pose(i, item)[:3])) for i, item in enumerate(self.items))
        return (*self.fixtures, *parked)

    def sample_episode(self, seed: int) -> EpisodePlan:
        """A shovel in its rest area (yaw ``shovel_yaw`` +- ``yaw_range``) and a clump in the litter box;
        targets ``shovel`` and ``litter``."""
        rng = np.random.default_rng(seed)
        shovel = self.shovels[int(rng.integers(len(self.shovels)))]
        clump = self.litter[int(rng.integers(len(self.litter)))]
        poses = {item.name: park_pose(i, item) for i, item in enumerate(self.items)}
        yaw = self.shovel_yaw + float(rng.uniform(-self.yaw_range, self.yaw_range))
        extents = footprint_extents(shovel, yaw)
        room = np.asarray(self.shovel_area.half) - extents
        if np.any(room < 0):
            raise ConfigError(f"scooping: shovel {shovel.name} does not fit in its rest area {self.shovel_area}")
        x, y = np.asarray(self.shovel_area.center) + rng.uniform(-room, room)
        poses[shovel.name] = np.array([x, y, self.shovel_area.z + shovel.half_height, 0.0, 0.0, yaw])
        (cx, cy) = sample_positions(rng, [clump.radius], [self.litter_area], clearance=0.0)[0]
        clump_yaw = rng.uniform(-np.pi, np.pi)
        poses[clump.name] = np.array([cx, cy, self.litter_box.z + clump.half_height, 0.0, 0.0, clump_yaw])
        return EpisodePlan(seed=seed, object_poses=poses, targets={"shovel": shovel, "litter": clump})

    def blade_pose(self, env: H2LEnv, shovel: Item) -> np.ndarray:
        """``(4, 4)`` world pose of ``shovel``'s blade."""
        body = geometry.make_pose(body_rotation(env, shovel.name), body_position(env, shovel.name))
        part = blade(shovel)
        return np.asarray(body @ geometry.make_pose(geometry.rpy_to_matrix(part.rpy), part.pos))

    def on_shovel(self, env: H2LEnv, shovel: Item, clump: Item) -> bool:
        """Whether ``clump`` rests on the top face of ``shovel``'s blade (in the blade's frame)."""
        local = geometry.transform_points(
            geometry.pose_inverse(self.blade_pose(env, shovel)), body_position(env, clump.name)[None]
        )[0]
        hx, hy, hz = blade(shovel).size
        top = hz + 2.0 * clump.half_height + ON_BLADE_MARGIN_M
        return bool(abs(local[0]) <= hx and abs(local[1]) <= hy and hz <= local[2] <= top)

    def conditions(self, env: H2LEnv, plan: EpisodePlan) -> tuple[dict[str, bool], dict[str, str]]:
        shovel, clump = plan.targets["shovel"], plan.targets["litter"]
        position, litter_at, raised, clump_raised, gap = self._state(env, plan)
        tilt = float(geometry.tilt(body_rotation(env, shovel.name)))
        blade_at = self.blade_pose(env, shovel)[:2, 3]
        over_bin = bool(np.all(np.abs(blade_at - self.bin.center) <= np.asarray(self.bin.half) + OVER_BIN_MARGIN_M))
        in_bin = self.bin.contains(litter_at)
        back = self.shovel_area.contains(position[:2]) and abs(raised) <= self.rest_tolerance and tilt <= self.flat_tilt
        conditions = {
            "grasp": raised >= self.lift and gap <= self.grasp_distance,
            "scoop": self.on_shovel(env, shovel, clump) and clump_raised >= self.lift,
            "tilt": tilt >= self.tilt_angle and over_bin,
            "dump": in_bin,
            "place_back": bool(back and in_bin),
        }
        where = np.round(litter_at, 3).tolist()
        why = {
            "grasp": f"{shovel.name} lifted {raised * 100:.1f} cm, {gap * 100:.1f} cm from the {self.hand} hand",
            "scoop": f"{clump.name} at {where}, not lifted on {shovel.name}",
            "tilt": f"{shovel.name} tilted {np.degrees(tilt):.0f} deg, {'over' if over_bin else 'not over'} the bin",
            "dump": f"{clump.name} at {where}, outside the bin",
            "place_back": f"{shovel.name} at {np.round(position, 3).tolist()}, tilted {np.degrees(tilt):.0f} deg, "
            f"{raised * 100:+.1f} cm from its rest height; {clump.name} {'in' if in_bin else 'out of'} the bin",
        }
        return conditions, why

    def lost(self, env: H2LEnv, plan: EpisodePlan) -> str | None:
        """The shovel out of the hand, or the clump neither on the shovel nor in the bin, more than ``FALLEN_M``
        below where it rested has fallen off its stand."""
        shovel, clump = plan.targets["shovel"], plan.targets["litter"]
        _, litter_at, raised, clump_raised, gap = self._state(env, plan)
        if -raised > FALLEN_M and gap > self.grasp_distance:
            return f"{shovel.name} fell {-raised * 100:.1f} cm off its stand"
        if -clump_raised > FALLEN_M and not self.bin.contains(litter_at) and not self.on_shovel(env, shovel, clump):
            return f"{clump.name} fell {-clump_raised * 100:.1f} cm, outside the bin"
        return None

    def _state(self, env: H2LEnv, plan: EpisodePlan) -> tuple[np.ndarray, np.ndarray, float, float, float]:
        """The shovel's and the clump's ``(3,)`` positions, their heights above their resting heights and the
        shovel's distance from the hand's grasp point (m)."""
        shovel, clump = plan.targets["shovel"], plan.targets["litter"]
        position, litter_at = body_position(env, shovel.name), body_position(env, clump.name)
        raised = float(position[2] - plan.object_poses[shovel.name][2])
        clump_raised = float(litter_at[2] - plan.object_poses[clump.name][2])
        return position, litter_at, raised, clump_raised, float(np.linalg.norm(position - grasp_point(env, self.hand)))
