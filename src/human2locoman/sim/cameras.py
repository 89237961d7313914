"""Offscreen camera rendering: the stereo ``main`` image, wrist images and the third-person view.

One ``mujoco.Renderer`` per resolution, created on first use and reused. The egocentric views hide geom
group 4 (the human's own head and torso); the third-person view shows it. Shadows, reflections and the
skybox are scene flags switched by :class:`RenderConfig` (they dominate CPU rendering time).
Set ``MUJOCO_GL=egl`` before importing mujoco to render headless.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from human2locoman.errors import ConfigError
from human2locoman.sim.scene import THIRD_PERSON_CAMERA

STEREO_CAMERAS = ("main_left", "main_right")
WRIST_CAMERAS = {"right": "right_wrist", "left": "left_wrist"}
SELF_GROUP = 4
"""Geom group of the parts of an embodiment that its own cameras must not see."""
COARSE_SLICES, COARSE_STACKS = 12, 6
"""Tessellation of spheres and capsules unless ``RenderConfig.smooth_primitives`` (MuJoCo's is 28, 16)."""

Size = tuple[int, int]


@dataclass(frozen=True)
class RenderConfig:
    """Image sizes ``(H, W)`` per view and the costly effects.

    ``main`` is the side-by-side stereo image: each eye is ``(H, W / 2)``. ``multisample`` is 4x
    anti-aliasing; ``smooth_primitives`` draws spheres and capsules with MuJoCo's default tessellation
    instead of a coarse one. ``shadow_size`` is the shadow map's side in texels (MuJoCo's default 4096
    costs ~100 ms a frame on CPU; 1024 ~10 ms).
    """

    main: Size = (120, 320)
    wrist: Size = (120, 160)
    third_person: Size = (240, 320)
    shadows: bool = False
    reflections: bool = False
    skybox: bool = False
    multisample: bool = False
    smooth_primitives: bool = False
    shadow_size: int = 1024

    def __post_init__(self) -> None:
        for name in ("main", "wrist", "third_person"):
            size = getattr(self, name)
            if len(size) != 2 or not all(isinstance(v, int) and v > 0 for v in size):
                raise ConfigError(f"render.{name} must be (height, width) positive integers, got {size}")
        if self.shadow_size <= 0:
            raise ConfigError(f"render.shadow_size must be positive, got {self.shadow_size}")
        if self.main[1] % 2:
            raise ConfigError(f"render.main width must be even (two eyes side by side), got {self.main[1]}")

    @classmethod
    def quick(cls) -> RenderConfig:
        """Small images, no shadows or reflections: fast data generation and evaluation."""
        return cls()

    @classmethod
    def full(cls) -> RenderConfig:
        """The paper's recorded resolution (480x1280 main, 480x640 wrist) with all effects."""
        return cls(
            main=(480, 1280),
            wrist=(480, 640),
            third_person=(480, 640),
            shadows=True,
            reflections=True,
            skybox=True,
            multisample=True,
            smooth_primitives=True,
        )

    @property
    def eye(self) -> Size:
        """One eye of the stereo pair."""
        return (self.main[0], self.main[1] // 2)

    def largest(self) -> Size:
        """The framebuffer needed to render every view."""
        sizes = (self.eye, self.wrist, self.third_person)
        return (max(s[0] for s in sizes), max(s[1] for s in sizes))


class CameraRig:
    """Renders the named cameras of one model; sets the model's visual quality from ``config``."""

    def __init__(self, model: mujoco.MjModel, config: RenderConfig) -> None:
        self.model = model
        self.config = config
        model.vis.quality.shadowsize = config.shadow_size
        if not config.multisample:
            model.vis.quality.offsamples = 0
        if not config.smooth_primitives:
            model.vis.quality.numslices = COARSE_SLICES
            model.vis.quality.numstacks = COARSE_STACKS
        self._renderers: dict[Size, mujoco.Renderer] = {}
        self._egocentric = mujoco.MjvOption()
        self._egocentric.geomgroup[SELF_GROUP] = 0
        self._outside = mujoco.MjvOption()
        self._outside.geomgroup[SELF_GROUP] = 1

    def camera_names(self) -> list[str]:
        return [self.model.camera(i).name for i in range(self.model.ncam)]

    def render(self, data: mujoco.MjData, camera: str, size: Size, egocentric: bool = True) -> np.ndarray:
        """``(H, W, 3)`` uint8 image of ``camera``."""
        if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise ConfigError(f"the model has no camera '{camera}' (cameras: {', '.join(self.camera_names())})")
        renderer = self._renderer(size)
        renderer.update_scene(data, camera=camera, scene_option=self._egocentric if egocentric else self._outside)
        return renderer.render()

    def main(self, data: mujoco.MjData) -> np.ndarray:
        """``(H, W, 3)`` the stereo image: left eye | right eye."""
        return np.concatenate([self.render(data, name, self.config.eye) for name in STEREO_CAMERAS], axis=1)

    def wrist(self, data: mujoco.MjData, arm: str) -> np.ndarray:
        """``(H, W, 3)`` the wrist camera of ``arm`` (``right`` | ``left``)."""
        return self.render(data, WRIST_CAMERAS[arm], self.config.wrist)

    def third_person(self, data: mujoco.MjData) -> np.ndarray:
        """``(H, W, 3)`` the world camera used for videos."""
        return self.render(data, THIRD_PERSON_CAMERA, self.config.third_person, egocentric=False)

    def close(self) -> None:
        """Free the GL contexts."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()

    def _renderer(self, size: Size) -> mujoco.Renderer:
        renderer = self._renderers.get(size)
        if renderer is None:
            framebuffer = (self.model.vis.global_.offheight, self.model.vis.global_.offwidth)
            if size[0] > framebuffer[0] or size[1] > framebuffer[1]:
                raise ConfigError(f"image size {size} exceeds the model's offscreen framebuffer {framebuffer}")
            renderer = mujoco.Renderer(self.model, height=size[0], width=size[1])
            flags = renderer.scene.flags
            flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.config.shadows
            flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = self.config.reflections
            flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = self.config.skybox
            self._renderers[size] = renderer
        return renderer
