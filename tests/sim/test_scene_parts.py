"""Compound objects (several geoms on one body), hollow cups and builtin textures."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

from human2locoman.errors import ConfigError
from human2locoman.sim.scene import (
    GeomPart,
    ObjectSpec,
    Texture,
    build_model,
    geom_volume,
    hollow_cylinder_parts,
    object_body_name,
)
from human2locoman.tasks.base import Item

RADIUS, HALF_HEIGHT, WALL = 0.03, 0.04, 0.003
CUP = ObjectSpec(
    "cup", "cylinder", (RADIUS, HALF_HEIGHT), (0.5, 0.0, HALF_HEIGHT), mass=0.05,
    parts=hollow_cylinder_parts(RADIUS, HALF_HEIGHT, WALL, segments=12),
)  # fmt: skip
SHOVEL = ObjectSpec(
    "shovel",
    "box",
    (0.12, 0.03, 0.01),
    (0.5, 0.3, 0.2),
    mass=0.08,
    parts=(
        GeomPart("capsule", (0.008, 0.05), (-0.06, 0.0, 0.0), (0.0, np.pi / 2, 0.0), rgba=(0.2, 0.2, 0.2, 1.0)),
        GeomPart("box", (0.05, 0.03, 0.002), (0.06, 0.0, -0.006)),
        GeomPart("box", (0.05, 0.002, 0.006), (0.06, 0.028, 0.0)),
        GeomPart("box", (0.05, 0.002, 0.006), (0.06, -0.028, 0.0)),
    ),
)


def geom_ids(model: mujoco.MjModel, name: str) -> np.ndarray:
    body = model.body(object_body_name(name)).id
    return np.flatnonzero(model.geom_bodyid == body)


def test_compound_bodies_carry_their_parts_and_the_whole_mass() -> None:
    model = build_model("human", (CUP, SHOVEL))
    for spec in (CUP, SHOVEL):
        ids = geom_ids(model, spec.name)
        assert len(ids) == len(spec.parts)
        assert model.body(object_body_name(spec.name)).mass[0] == pytest.approx(spec.mass)
        volumes = np.array([part.volume for part in spec.parts])
        np.testing.assert_allclose(model.geom_size[ids, 0], [part.size[0] for part in spec.parts])
        np.testing.assert_allclose(model.geom_pos[ids], [part.pos for part in spec.parts], atol=1e-12)
        assert sum(volumes) == pytest.approx(sum(geom_volume(p.shape, p.size) for p in spec.parts))
    handle = geom_ids(model, "shovel")[0]
    np.testing.assert_allclose(model.geom_rgba[handle], (0.2, 0.2, 0.2, 1.0))
    assert model.geom_type[handle] == mujoco.mjtGeom.mjGEOM_CAPSULE
    # The cup's bottom is heavier than its centre: the centre of mass sits below the body origin.
    assert model.body_ipos[model.body(object_body_name("cup")).id][2] < 0.0


def test_the_cup_wall_fits_inside_its_envelope_without_gaps() -> None:
    parts = hollow_cylinder_parts(RADIUS, HALF_HEIGHT, WALL, segments=12)
    walls = parts[1:]
    for wall in walls:
        centre = np.hypot(*wall.pos[:2])
        outer_corner = np.hypot(centre + wall.size[0], wall.size[1])
        inner_corner = np.hypot(centre - wall.size[0], wall.size[1])
        assert centre + wall.size[0] == pytest.approx(RADIUS), "the outer face touches the envelope"
        assert outer_corner <= RADIUS / np.cos(np.pi / 12) + WALL / 2, "its corners stick out by less than a wall"
        assert inner_corner >= (RADIUS - WALL) / np.cos(np.pi / 12) - 1e-9, "neighbouring wall boxes meet"
        assert wall.pos[2] + wall.size[2] == pytest.approx(HALF_HEIGHT)
    assert parts[0].pos[2] - parts[0].size[1] == pytest.approx(-HALF_HEIGHT)
    with pytest.raises(ConfigError, match="hollow cylinder"):
        hollow_cylinder_parts(RADIUS, HALF_HEIGHT, RADIUS)


def test_a_ball_dropped_into_the_hollow_cup_stays_inside() -> None:
    ball = ObjectSpec("ball", "sphere", (0.02,), (0.505, 0.004, 0.2), mass=0.003, friction=0.8)
    model = build_model("human", (CUP, ball))
    data = mujoco.MjData(model)
    heights = []
    for _ in range(800):
        mujoco.mj_step(model, data)
        heights.append(data.body(object_body_name("ball")).xpos[2])
    cup, rest = data.body(object_body_name("cup")).xpos, data.body(object_body_name("ball")).xpos
    assert np.hypot(*(rest - cup)[:2]) < RADIUS - WALL, "the ball is within the wall"
    assert rest[2] == pytest.approx(WALL + 0.02, abs=0.002), "the ball rests on the cup's bottom, inside"
    assert min(heights) > 0.0, "its centre never passed through the bottom disc"
    assert cup[2] == pytest.approx(HALF_HEIGHT, abs=0.002), "the cup still stands on the floor"


def render_object(spec: ObjectSpec) -> np.ndarray:
    """``(32, 32, 3)`` uint8 close-up of ``spec``."""
    model = build_model("human", (spec,), framebuffer=(32, 32))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    camera = mujoco.MjvCamera()
    camera.lookat[:] = spec.pos
    camera.distance, camera.azimuth, camera.elevation = 0.3, 160.0, -30.0
    with mujoco.Renderer(model, 32, 32) as renderer:
        renderer.update_scene(data, camera)
        return renderer.render().copy()


def test_a_textured_object_renders_in_both_colours() -> None:
    box = ObjectSpec("crate", "box", (0.05, 0.05, 0.05), (0.5, 0.0, 1.0), rgba=(0.8, 0.3, 0.2, 1.0), fixed=True)
    plain = render_object(box).reshape(-1, 3).astype(int)
    for kind in ("checker", "gradient", "noise"):
        textured = ObjectSpec(**{**box.__dict__, "texture": Texture(kind, (0.9, 0.1, 0.1), (0.1, 0.1, 0.9))})
        pixels = render_object(textured).reshape(-1, 3).astype(int)
        reddish = np.sum(pixels[:, 0] > pixels[:, 2] + 40)
        bluish = np.sum(pixels[:, 2] > pixels[:, 0] + 40)
        assert reddish > 10 and bluish > 10, f"{kind}: {reddish} red and {bluish} blue pixels"
    assert np.sum(plain[:, 2] > plain[:, 0] + 40) == 0, "the plain box has no blue"


def test_items_read_parts_and_textures_from_config() -> None:
    raw = {
        "name": "mug",
        "shape": "cylinder",
        "size": [0.03, 0.04],
        "parts": [
            {"shape": "cylinder", "size": [0.03, 0.002], "pos": [0, 0, -0.038]},
            {"shape": "sphere", "size": [0.01]},
        ],
        "texture": {"kind": "noise", "rgb1": [0.1, 0.1, 0.1], "rgb2": [0.9, 0.9, 0.9]},
    }
    item = Item.from_dict(raw, "cups[0]")
    assert [p.shape for p in item.parts] == ["cylinder", "sphere"] and item.parts[0].pos == (0.0, 0.0, -0.038)
    assert item.texture == Texture("noise", (0.1, 0.1, 0.1), (0.9, 0.9, 0.9))
    assert item.spec((0.0, 0.0, 0.0)).parts == item.parts and item.half_height == 0.04
    for bad, match in (
        ({"parts": [{"shape": "cone", "size": [1]}]}, r"cups\[0\]\.parts\[0\]\.shape"),
        ({"parts": [{"shape": "box", "size": [0.1, 0.1]}]}, r"cups\[0\]\.parts\[0\]\.size"),
        ({"parts": [{"shape": "box", "size": [0.1, 0.1, 0.1], "colour": 1}]}, "unknown key"),
        ({"texture": {"kind": "stripes", "rgb1": [0, 0, 0], "rgb2": [1, 1, 1]}}, "texture kind"),
        ({"texture": {"kind": "checker", "rgb1": [0, 0, 2], "rgb2": [1, 1, 1]}}, "0..1"),
        ({"texture": {"kind": "checker"}}, r"cups\[0\]\.texture"),
    ):
        with pytest.raises(ConfigError, match=match):
            Item.from_dict({**raw, **bad}, "cups[0]")
