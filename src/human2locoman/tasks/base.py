"""The task interface: scene objects from a config, per-episode placements, substeps, success and task score.

A task is data (a YAML file under ``configs/tasks/``) plus a small class that knows its substeps. Scoring
follows the paper (Sec. IV-B): a rollout succeeds when every substep is done; its task score is one point
per completed substep plus one for completing the task. Substeps are latched in order: a substep counts
once its condition has held while every earlier substep was already done.

World frame (as :mod:`human2locoman.sim.scene`): origin on the floor below the embodiment at reset, x
forward, y left, z up. Placements are world poses ``(6,)`` xyz + rpy.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeVar

import mujoco
import numpy as np

from human2locoman.errors import ConfigError
from human2locoman.sim.scene import SIZE_COUNT, GeomPart, ObjectSpec, Texture, object_body_name

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv

PARK_ORIGIN = (-3.0, -2.5)
"""World xy where unused objects of a set wait, in a row along +y, far behind the embodiment."""
PARK_SPACING = 0.3
PLACEMENT_TRIES = 200


def config_floats(value: Any, count: int, where: str) -> tuple[float, ...]:
    """``count`` finite numbers from a config value, or a ConfigError naming ``where``."""
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: expected {count} numbers, got {value!r}") from None
    if len(out) != count or not np.all(np.isfinite(out)):
        raise ConfigError(f"{where}: expected {count} finite numbers, got {value!r}")
    return out


@dataclass(frozen=True)
class Area:
    """An axis-aligned rectangle on a surface: ``center`` (x, y), ``half`` extents (hx, hy), surface height ``z``.

    Objects placed in it keep their whole footprint inside, or only their centre when ``centres`` (for a
    narrow stand an object may overhang)."""

    center: tuple[float, float]
    half: tuple[float, float]
    z: float = 0.0
    centres: bool = False

    def __post_init__(self) -> None:
        if len(self.center) != 2 or len(self.half) != 2 or min(self.half) < 0 or not np.isfinite(self.z):
            raise ConfigError(f"area needs center (x, y), half (hx, hy) >= 0 and a finite z, got {self}")

    @classmethod
    def from_dict(cls, raw: dict[str, Any], where: str) -> Area:
        return cls(
            center=config_floats(raw.get("center"), 2, f"{where}.center"),  # type: ignore[arg-type]
            half=config_floats(raw.get("half"), 2, f"{where}.half"),  # type: ignore[arg-type]
            z=float(raw.get("z", 0.0)),
            centres=bool(raw.get("centres", False)),
        )

    def mirrored(self) -> Area:
        """The same rectangle reflected across the xz plane (right <-> left)."""
        return Area((self.center[0], -self.center[1]), self.half, self.z, self.centres)

    def room(self, radius: float) -> np.ndarray:
        """``(2,)`` how far (m) the centre of an object of footprint ``radius`` may move from the area's centre."""
        return np.asarray(self.half) - (0.0 if self.centres else radius)

    def contains(self, xy: np.ndarray, margin: float = 0.0) -> bool:
        """True when ``xy (2,)`` lies inside the rectangle shrunk by ``margin``."""
        offset = np.abs(np.asarray(xy[:2], dtype=np.float64) - self.center)
        return bool(np.all(offset <= np.asarray(self.half) - margin))


def part_from_dict(raw: Any, where: str) -> GeomPart:
    """A :class:`GeomPart` from its config entry ``{shape, size, pos?, rpy?, rgba?}``."""
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: expected a mapping with shape and size, got {raw!r}")
    unknown = set(raw) - {"shape", "size", "pos", "rpy", "rgba"}
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}")
    shape = str(raw.get("shape"))
    if shape not in SIZE_COUNT:
        raise ConfigError(f"{where}.shape: must be one of {sorted(SIZE_COUNT)}, got {shape!r}")
    rgba = raw.get("rgba")
    return GeomPart(
        shape=shape,  # type: ignore[arg-type]
        size=config_floats(raw.get("size"), SIZE_COUNT[shape], f"{where}.size"),
        pos=config_floats(raw.get("pos", (0, 0, 0)), 3, f"{where}.pos"),  # type: ignore[arg-type]
        rpy=config_floats(raw.get("rpy", (0, 0, 0)), 3, f"{where}.rpy"),  # type: ignore[arg-type]
        rgba=None if rgba is None else config_floats(rgba, 4, f"{where}.rgba"),  # type: ignore[arg-type]
    )


def texture_from_dict(raw: Any, where: str) -> Texture:
    """A :class:`Texture` from its config entry ``{kind: checker | gradient | noise, rgb1, rgb2}``."""
    if not isinstance(raw, dict) or set(raw) != {"kind", "rgb1", "rgb2"}:
        raise ConfigError(f"{where}: expected {{kind, rgb1, rgb2}}, got {raw!r}")
    return Texture(
        kind=str(raw["kind"]),  # type: ignore[arg-type]
        rgb1=config_floats(raw["rgb1"], 3, f"{where}.rgb1"),  # type: ignore[arg-type]
        rgb2=config_floats(raw["rgb2"], 3, f"{where}.rgb2"),  # type: ignore[arg-type]
    )


@dataclass(frozen=True)
class Item:
    """A graspable object of a task's object set: an :class:`ObjectSpec` without its pose.

    ``shape`` / ``size`` are its geom, or with ``parts`` (compound objects) its envelope; ``texture`` its
    look (see :class:`ObjectSpec`)."""

    name: str
    shape: str
    size: tuple[float, ...]
    rgba: tuple[float, float, float, float] = (0.8, 0.3, 0.2, 1.0)
    mass: float = 0.05
    friction: float = 1.5
    parts: tuple[GeomPart, ...] = ()
    texture: Texture | None = None

    def __post_init__(self) -> None:
        self.spec((0.0, 0.0, 0.0))  # ObjectSpec validates name, shape, size, colour, mass, parts and texture

    @classmethod
    def from_dict(cls, raw: dict[str, Any], where: str) -> Item:
        unknown = set(raw) - {"name", "shape", "size", "rgba", "mass", "friction", "parts", "texture"}
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}")
        parts = raw.get("parts", [])
        if not isinstance(parts, list):
            raise ConfigError(f"{where}.parts: expected a list of geoms, got {parts!r}")
        try:
            return cls(
                name=str(raw["name"]),
                shape=str(raw["shape"]),
                size=tuple(float(s) for s in raw["size"]),
                rgba=config_floats(raw.get("rgba", (0.8, 0.3, 0.2, 1.0)), 4, f"{where}.rgba"),  # type: ignore[arg-type]
                mass=float(raw.get("mass", 0.05)),
                friction=float(raw.get("friction", 1.5)),
                parts=tuple(part_from_dict(part, f"{where}.parts[{i}]") for i, part in enumerate(parts)),
                texture=None if raw.get("texture") is None else texture_from_dict(raw["texture"], f"{where}.texture"),
            )
        except KeyError as missing:
            raise ConfigError(f"{where}: missing key {missing}") from None
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: {exc}") from None

    def spec(self, pos: tuple[float, float, float], yaw: float = 0.0) -> ObjectSpec:
        return ObjectSpec(
            name=self.name,
            shape=self.shape,  # type: ignore[arg-type]
            size=self.size,
            pos=pos,
            rpy=(0.0, 0.0, yaw),
            mass=self.mass,
            rgba=self.rgba,
            friction=self.friction,
            parts=self.parts,
            texture=self.texture,
        )

    @property
    def half_height(self) -> float:
        """Half of the height when resting upright (cylinders and capsules stand on their axis)."""
        if self.shape == "box":
            return self.size[2]
        if self.shape == "sphere":
            return self.size[0]
        if self.shape == "capsule":
            return self.size[0] + self.size[1]
        return self.size[1]

    @property
    def radius(self) -> float:
        """Radius of the footprint's bounding circle (any yaw)."""
        if self.shape == "box":
            return float(np.hypot(self.size[0], self.size[1]))
        return self.size[0]

    @property
    def grasp_width(self) -> float:
        """Width between the fingers when pinched across its narrow horizontal side."""
        return 2.0 * (min(self.size[0], self.size[1]) if self.shape == "box" else self.size[0])


def fixture_from_dict(raw: dict[str, Any], where: str) -> ObjectSpec:
    """A fixed scene object (table, platform, basket wall) from its config entry."""
    try:
        shape = str(raw["shape"])
        return ObjectSpec(
            name=str(raw["name"]),
            shape=shape,  # type: ignore[arg-type]
            size=config_floats(raw["size"], SIZE_COUNT.get(shape, 0), f"{where}.size"),
            pos=config_floats(raw["pos"], 3, f"{where}.pos"),  # type: ignore[arg-type]
            rpy=config_floats(raw.get("rpy", (0, 0, 0)), 3, f"{where}.rpy"),  # type: ignore[arg-type]
            rgba=config_floats(raw.get("rgba", (0.6, 0.6, 0.6, 1.0)), 4, f"{where}.rgba"),  # type: ignore[arg-type]
            fixed=True,
            friction=float(raw.get("friction", 1.0)),
        )
    except KeyError as missing:
        raise ConfigError(f"{where}: missing key {missing}") from None


_Named = TypeVar("_Named")


def chosen(items: Mapping[str, _Named], names: Any, where: str, least: int = 1) -> tuple[_Named, ...]:
    """The ``items`` that ``names`` (a config list at ``where``) picks, in its order; a ConfigError when it names
    an unknown one or picks fewer than ``least``."""
    names = list(names or [])
    missing = [name for name in names if name not in items]
    if missing:
        raise ConfigError(f"{where} names unknown objects {missing} (known: {sorted(items)})")
    if len(names) < least:
        raise ConfigError(f"{where} needs at least {least} object(s), got {len(names)}")
    return tuple(items[name] for name in names)


def sample_positions(
    rng: np.random.Generator,
    radii: list[float],
    areas: list[Area],
    keepout: list[tuple[np.ndarray, float]] = (),  # type: ignore[assignment]
    clearance: float = 0.01,
) -> np.ndarray:
    """``(n, 2)`` xy positions, object ``i`` of radius ``radii[i]`` in ``areas[i]``, no two footprints (nor a
    keep-out circle ``(xy, radius)``) closer than ``clearance``. Rejection sampling; a ConfigError when the
    areas are too small."""
    placed: list[tuple[np.ndarray, float]] = list(keepout)
    out = np.zeros((len(radii), 2))
    for i, (radius, area) in enumerate(zip(radii, areas, strict=True)):
        room = area.room(radius)
        if np.any(room < 0):
            raise ConfigError(f"placement: an object of radius {radius:.3f} m does not fit in area {area}")
        for _ in range(PLACEMENT_TRIES):
            xy = np.asarray(area.center) + rng.uniform(-room, room)
            if all(np.linalg.norm(xy - c) >= radius + r + clearance for c, r in placed):
                break
        else:
            raise ConfigError(f"placement: no free spot for object {i} in area {area} after {PLACEMENT_TRIES} tries")
        placed.append((xy, radius))
        out[i] = xy
    return out


def park_pose(index: int, item: Item) -> np.ndarray:
    """``(6,)`` the waiting pose of an unused object (resting on the floor, far behind the embodiment)."""
    return np.array([PARK_ORIGIN[0], PARK_ORIGIN[1] + index * PARK_SPACING, item.half_height, 0.0, 0.0, 0.0])


@dataclass
class EpisodePlan:
    """One episode's randomisation: world poses of every free object and the task-specific targets
    (e.g. which toy each hand collects)."""

    seed: int
    object_poses: dict[str, np.ndarray]
    targets: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class TaskResult:
    """Outcome of one rollout. ``flags (T, S)`` per step, whether each substep was done by then."""

    substeps: tuple[str, ...]
    flags: np.ndarray
    explanation: str

    @property
    def done(self) -> np.ndarray:
        """``(S,)`` the substeps completed by the end."""
        return self.flags[-1] if len(self.flags) else np.zeros(len(self.substeps), dtype=bool)

    @property
    def success(self) -> bool:
        return bool(np.all(self.done))

    @property
    def score(self) -> int:
        """The paper's task score: one point per completed substep, one more for completing the task."""
        return int(self.done.sum()) + int(self.success)

    @property
    def max_score(self) -> int:
        return len(self.substeps) + 1


class SubstepMonitor:
    """Latches a task's substeps in order from per-step conditions and keeps their flags over time.

    A substep's condition is a bool, or ``{part: bool}`` when it has parts that may happen at different times
    (each toy of a bimanual collection is grasped when its hand gets to it): each part latches on its own and
    the substep is done once all have."""

    def __init__(self, substeps: tuple[str, ...]) -> None:
        self.substeps = substeps
        self._done = np.zeros(len(substeps), dtype=bool)
        self._parts: dict[str, set[str]] = {name: set() for name in substeps}
        self._history: list[np.ndarray] = []
        self._last_failure: str = ""

    def update(self, conditions: Mapping[str, bool | Mapping[str, bool]], why_not: Mapping[str, str]) -> np.ndarray:
        """Record one step: ``conditions[name]`` whether the substep's condition (or each of its parts) holds
        now, ``why_not[name]`` why not (for the explanation). Returns ``(S,)`` the done flags."""
        for i, name in enumerate(self.substeps):
            if self._done[i]:
                continue
            condition = conditions[name]
            if isinstance(condition, Mapping):
                self._parts[name].update(part for part, holds in condition.items() if holds)
                self._done[i] = self._parts[name] >= set(condition)
            else:
                self._done[i] = bool(condition)
            if not self._done[i]:
                self._last_failure = why_not.get(name, "")
                break
        self._history.append(self._done.copy())
        return self._done.copy()

    def result(self) -> TaskResult:
        flags = np.array(self._history, dtype=bool).reshape(-1, len(self.substeps))
        done = flags[-1] if len(flags) else np.zeros(len(self.substeps), dtype=bool)
        if np.all(done):
            explanation = "all substeps done"
        else:
            missing = self.substeps[int(np.argmin(done))]
            explanation = f"substep '{missing}' not done" + (f": {self._last_failure}" if self._last_failure else "")
        return TaskResult(self.substeps, flags, explanation)


class Task(abc.ABC):
    """A household task for one embodiment (``human`` | ``locoman``), mode and object set."""

    name: str
    substeps: tuple[str, ...]

    def __init__(self, body: str, mode: str, object_set: str) -> None:
        self.body = body
        self.mode = mode
        self.object_set = object_set

    @abc.abstractmethod
    def objects(self) -> tuple[ObjectSpec, ...]:
        """Every object of the scene (fixtures and the free objects of the set) for ``EnvConfig.objects``."""

    @abc.abstractmethod
    def sample_episode(self, seed: int) -> EpisodePlan:
        """The placements and targets of episode ``seed`` (deterministic in the seed)."""

    @abc.abstractmethod
    def conditions(self, env: H2LEnv, plan: EpisodePlan) -> tuple[dict[str, Any], dict[str, str]]:
        """Whether each substep's condition (a bool, or ``{part: bool}``, see :class:`SubstepMonitor`) holds in
        the simulator now, and a reason for each that does not."""

    def lost(self, env: H2LEnv, plan: EpisodePlan) -> str | None:
        """Why the episode can no longer succeed (e.g. its object fell to the floor), or None while it can; a
        rollout ends there (``RolloutConfig.stop_on_loss``). The default: it always can."""
        return None

    def monitor(self) -> SubstepMonitor:
        return SubstepMonitor(self.substeps)


FALLEN_M = 0.05
"""How far below its resting height an object out of every hand counts as fallen off its support (every layout
rests its objects at least 7 cm above the floor, on a platform, stand, shelf or table: the robot's litter box is the
lowest)."""


def body_position(env: H2LEnv, name: str) -> np.ndarray:
    """``(3,)`` world position of task object ``name``."""
    return np.array(env.data.xpos[env.model.body(object_body_name(name)).id])


def grasp_point(env: H2LEnv, hand: str) -> np.ndarray:
    """``(3,)`` world point where ``hand`` holds objects: the robot's eef site, the human's thumb-index midpoint."""
    model, data = env.model, env.data
    if env.config.embodiment == "locoman":
        return np.array(data.site_xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{hand}_eef")])
    tips = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{hand}_{f}_tip") for f in ("thumb", "index")]
    return np.asarray(data.site_xpos[tips].mean(axis=0))
