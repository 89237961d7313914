"""The stereo main image: two different eyes side by side at the configured size; the third-person view."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from human2locoman.embodiments import default_registry
from human2locoman.errors import ConfigError
from human2locoman.sim.cameras import STEREO_CAMERAS, RenderConfig
from human2locoman.sim.env import EnvConfig, H2LEnv
from human2locoman.sim.scene import THIRD_PERSON_CAMERA, ObjectSpec

RED = (1.0, 0.0, 0.0, 1.0)
RED_BLOCK = ObjectSpec("marker", "box", (0.05, 0.05, 0.05), (0.9, 0.0, 1.0), fixed=True, rgba=RED)


def red_columns(image: np.ndarray) -> np.ndarray:
    """Mean column of the strongly red pixels."""
    r, g, b = (image[..., k].astype(int) for k in range(3))
    _, cols = np.nonzero((r > 150) & (g < 60) & (b < 60))
    assert cols.size > 0, "the red marker is not in view"
    return cols.mean()


@pytest.fixture
def env() -> H2LEnv:
    render = RenderConfig(main=(48, 128), wrist=(24, 32), third_person=(30, 40))
    environment = H2LEnv(EnvConfig(embodiment="human", mode="bimanual", render=render, objects=(RED_BLOCK,)))
    environment.reset(seed=0)
    command = environment.default_command()
    command[3:6] = 0.0  # look straight ahead at the marker
    environment.step(command)
    yield environment
    environment.close()


def test_main_is_left_then_right_eye_at_the_configured_size(env: H2LEnv) -> None:
    main = env.observation()["images"]["main"]
    assert main.shape == (48, 128, 3) and main.dtype == np.uint8
    left, right = main[:, :64], main[:, 64:]
    eyes = [env.cameras.render(env.data, name, env.config.render.eye) for name in STEREO_CAMERAS]
    assert np.array_equal(left, eyes[0]) and np.array_equal(right, eyes[1])
    assert not np.array_equal(left, right), "the two eyes see the same image"
    # Seen from the left eye a point straight ahead lies further right in the image (positive disparity).
    disparity = red_columns(left) - red_columns(right)
    assert disparity > 0.5


def test_third_person_view_shows_the_body_the_eyes_do_not_see(env: H2LEnv) -> None:
    frame = env.render()
    assert frame.shape == (30, 40, 3) and frame.dtype == np.uint8
    without_body = env.cameras.render(env.data, THIRD_PERSON_CAMERA, (30, 40), egocentric=True)
    assert not np.array_equal(frame, without_body), "head and torso are missing from the third-person view"


WORKSPACE_MARKER = {
    "human": (0.55, 0.0, 0.8),
    "locoman": (0.45, 0.0, 0.05),
    "locoman_bimanual": (0.7, 0.0, 0.05),
}
"""A point of each body's workspace in front of it, world frame (robot bimanual: the floor beyond the grippers)."""


@pytest.mark.parametrize(
    "name",
    [
        "human_unimanual_right",
        "human_bimanual",
        "locoman_unimanual_right",
        "locoman_unimanual_left",
        "locoman_bimanual",
    ],
)
def test_the_main_camera_sees_the_workspace(name: str) -> None:
    spec = default_registry()[name]
    if spec.body == "locoman":
        pytest.importorskip("human2locoman.sim.robot", exc_type=ImportError)
    position = WORKSPACE_MARKER.get(name, WORKSPACE_MARKER[spec.body])
    marker = ObjectSpec("marker", "box", (0.03, 0.03, 0.03), position, fixed=True, rgba=RED)
    render = RenderConfig(main=(48, 128), wrist=(48, 64), third_person=(30, 40))
    environment = H2LEnv(EnvConfig(embodiment=spec.body, mode=spec.mode, render=render, objects=(marker,)))  # type: ignore[arg-type]
    obs, _ = environment.reset(seed=0)
    main = obs["images"]["main"]
    for eye in (main[:, :64], main[:, 64:]):
        red_columns(eye)
    environment.close()


def test_unknown_cameras_and_bad_sizes_are_config_errors(env: H2LEnv) -> None:
    with pytest.raises(ConfigError):
        env.cameras.render(env.data, "no_such_camera", (8, 8))
    with pytest.raises(ConfigError, match="framebuffer"):
        env.cameras.render(env.data, "main_left", (4000, 4000))
    with pytest.raises(ConfigError):
        RenderConfig(wrist=(0, 10))
