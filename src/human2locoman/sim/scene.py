"""Compose a world: the embodiment's MJCF (robot or human) + the base scene (floor, lights) + task objects.

The embodiment's file is the root of the composed model, so its ``<option>`` (400 Hz physics, solver)
and its names (cameras ``main_left`` / ``main_right``, sites, joints) are kept as they are. The base scene
is attached under the prefix ``scene/``; objects are added with :class:`ObjectSpec`.

World frame: origin on the floor below the embodiment at reset, x forward, y left, z up. Object poses
are given in this frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from typing import Literal

import mujoco
import numpy as np

from human2locoman import geometry
from human2locoman.errors import ConfigError

Body = Literal["human", "locoman"]
Shape = Literal["box", "sphere", "cylinder", "capsule"]

ASSET_FILES: dict[str, str] = {"human": "human.xml", "locoman": "locoman.xml"}
BASE_FILE = "scene_base.xml"
BASE_PREFIX = "scene/"
THIRD_PERSON_CAMERA = "third_person"
SIZE_COUNT: dict[str, int] = {"box": 3, "sphere": 1, "cylinder": 2, "capsule": 2}
CLIP_NEAR, CLIP_FAR = 0.01, 30.0
"""Cameras' clipping distances (m): MuJoCo scales its defaults by the model's extent, which the 20 m floor
makes ~28 m, so the near plane would sit 28 cm ahead of every camera and cut the grippers and the floor."""

THIRD_PERSON_VIEW: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "human": ((1.5, -1.2, 1.95), (0.35, 0.0, 1.05)),
    "locoman": ((1.1, -0.95, 0.75), (0.2, 0.0, 0.25)),
}
"""Per body: (camera position, point it looks at), world frame."""

_GEOM_TYPES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
}


@dataclass(frozen=True)
class ObjectSpec:
    """A rigid task object: one primitive geom on its own body.

    ``size`` uses MuJoCo's half-sizes: box (hx, hy, hz), sphere (r,), cylinder and capsule (r, half
    length). ``pos`` / ``rpy`` are the world pose at reset. A ``fixed`` object (table, shelf, basket
    wall) is static; others are free bodies of ``mass`` kg. ``friction`` is the sliding coefficient.
    """

    name: str
    shape: Shape
    size: tuple[float, ...]
    pos: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mass: float = 0.1
    rgba: tuple[float, float, float, float] = (0.8, 0.3, 0.2, 1.0)
    fixed: bool = False
    friction: float = 1.0

    def __post_init__(self) -> None:
        where = f"object '{self.name}'"
        if not self.name or "/" in self.name:
            raise ConfigError(f"object name must be non-empty and without '/', got {self.name!r}")
        if self.shape not in SIZE_COUNT:
            raise ConfigError(f"{where}: shape must be one of {sorted(SIZE_COUNT)}, got {self.shape!r}")
        if len(self.size) != SIZE_COUNT[self.shape] or not all(np.isfinite(s) and s > 0 for s in self.size):
            raise ConfigError(f"{where}: a {self.shape} needs {SIZE_COUNT[self.shape]} positive size value(s)")
        for field_name, values, count in (("pos", self.pos, 3), ("rpy", self.rpy, 3), ("rgba", self.rgba, 4)):
            if len(values) != count or not np.all(np.isfinite(values)):
                raise ConfigError(f"{where}: {field_name} needs {count} finite values")
        if not self.fixed and not (np.isfinite(self.mass) and self.mass > 0):
            raise ConfigError(f"{where}: mass must be positive, got {self.mass}")
        if not (np.isfinite(self.friction) and self.friction >= 0):
            raise ConfigError(f"{where}: friction must be >= 0, got {self.friction}")


def embodiment_spec(body: Body) -> mujoco.MjSpec:
    """The embodiment's MJCF as a spec (``human.xml`` or ``locoman.xml``)."""
    if body not in ASSET_FILES:
        raise ConfigError(f"body must be one of {sorted(ASSET_FILES)}, got {body!r}")
    path = resources.files("human2locoman.sim").joinpath("assets", ASSET_FILES[body])
    return mujoco.MjSpec.from_string(path.read_text())


def build_spec(
    body: Body, objects: tuple[ObjectSpec, ...] = (), framebuffer: tuple[int, int] = (480, 640)
) -> mujoco.MjSpec:
    """The composed world as a spec. ``framebuffer`` (H, W) is the largest offscreen image rendered."""
    names = [o.name for o in objects]
    if len(set(names)) != len(names):
        raise ConfigError(f"object names must be unique, got {names}")
    spec = embodiment_spec(body)
    base = mujoco.MjSpec.from_string(resources.files("human2locoman.sim").joinpath("assets", BASE_FILE).read_text())
    spec.attach(base, prefix=BASE_PREFIX, frame=spec.worldbody.add_frame())
    spec.visual.global_.offheight = max(int(spec.visual.global_.offheight), framebuffer[0])
    spec.visual.global_.offwidth = max(int(spec.visual.global_.offwidth), framebuffer[1])
    _add_third_person_camera(spec, *THIRD_PERSON_VIEW[body])
    for obj in objects:
        _add_object(spec, obj)
    return spec


def build_model(
    body: Body, objects: tuple[ObjectSpec, ...] = (), framebuffer: tuple[int, int] = (480, 640)
) -> mujoco.MjModel:
    """The compiled world (see :func:`build_spec`), cameras clipping at ``CLIP_NEAR`` .. ``CLIP_FAR``."""
    model = build_spec(body, objects, framebuffer).compile()
    model.vis.map.znear = CLIP_NEAR / model.stat.extent
    model.vis.map.zfar = CLIP_FAR / model.stat.extent
    return model


def object_body_name(name: str) -> str:
    """The MuJoCo body name of a task object."""
    return f"object/{name}"


def _add_object(spec: mujoco.MjSpec, obj: ObjectSpec) -> None:
    quat = geometry.rpy_to_quat(obj.rpy)
    body = spec.worldbody.add_body(name=object_body_name(obj.name), pos=list(obj.pos), quat=list(quat))
    if not obj.fixed:
        body.add_freejoint(name=f"{object_body_name(obj.name)}/free")
    size = np.zeros(3)
    size[: len(obj.size)] = obj.size
    geom = body.add_geom(
        name=f"{object_body_name(obj.name)}/geom",
        type=_GEOM_TYPES[obj.shape],
        size=size,
        rgba=list(obj.rgba),
        friction=[obj.friction, 0.02, 0.001],
        condim=4,
    )
    if not obj.fixed:
        geom.mass = obj.mass


def _add_third_person_camera(spec: mujoco.MjSpec, position: tuple[float, ...], target: tuple[float, ...]) -> None:
    """A fixed world camera at ``position`` looking at ``target`` with the image's up towards +z."""
    pos = np.asarray(position, dtype=np.float64)
    forward = np.asarray(target, dtype=np.float64) - pos
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    # A MuJoCo camera looks along its -z axis, with x to the image's right and y up.
    rotation = np.stack([right, up, -forward], axis=-1)
    spec.worldbody.add_camera(
        name=THIRD_PERSON_CAMERA, pos=list(pos), quat=list(geometry.matrix_to_quat(rotation)), fovy=50.0
    )
