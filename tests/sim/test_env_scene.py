"""World composition: embodiment names kept, base scene prefixed, task objects from ObjectSpec."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

from human2locoman import geometry
from human2locoman.errors import ConfigError
from human2locoman.sim.cameras import RenderConfig
from human2locoman.sim.env import EnvConfig, H2LEnv
from human2locoman.sim.scene import THIRD_PERSON_CAMERA, ObjectSpec, build_model, object_body_name

TABLE = ObjectSpec("table", "box", (0.3, 0.4, 0.375), (0.6, 0.0, 0.375), fixed=True)
TINY = RenderConfig(main=(16, 32), wrist=(16, 16), third_person=(16, 16))
BOTTLE = ObjectSpec("bottle", "cylinder", (0.03, 0.08), (0.5, 0.1, 0.83), rpy=(0.0, 0.0, 0.7), mass=0.2)


def test_composed_world_keeps_names_and_adds_objects() -> None:
    model = build_model("human", (TABLE, BOTTLE), framebuffer=(300, 900))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for camera in ("main_left", "main_right", THIRD_PERSON_CAMERA):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) >= 0
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "scene/floor") >= 0
    table, bottle = (model.body(object_body_name(n)) for n in ("table", "bottle"))
    assert table.jntnum[0] == 0, "a fixed object has no joint"
    assert bottle.jntnum[0] == 1 and model.jnt_type[bottle.jntadr[0]] == mujoco.mjtJoint.mjJNT_FREE
    assert bottle.mass[0] == pytest.approx(0.2)
    np.testing.assert_allclose(data.body(object_body_name("bottle")).xpos, BOTTLE.pos)
    rotation = data.body(object_body_name("bottle")).xmat.reshape(3, 3)
    assert geometry.rotation_angle(rotation, geometry.rpy_to_matrix(BOTTLE.rpy)) < 1e-9
    assert model.vis.global_.offwidth >= 900 and model.vis.global_.offheight >= 300
    assert model.opt.timestep == pytest.approx(1 / 400), "the embodiment's 400 Hz option is kept"


def test_a_free_object_rests_on_a_fixed_one() -> None:
    model = build_model("human", (TABLE, BOTTLE))
    data = mujoco.MjData(model)
    for _ in range(400):
        mujoco.mj_step(model, data)
    resting = data.body(object_body_name("bottle")).xpos
    assert resting[2] == pytest.approx(0.75 + 0.08, abs=0.003), "the bottle stands on the table top"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"shape": "cone"}, "shape"),
        ({"size": (0.1, 0.1)}, "size"),
        ({"size": (0.1, -0.1, 0.1)}, "size"),
        ({"mass": 0.0}, "mass"),
        ({"pos": (0.0, np.nan, 0.0)}, "pos"),
        ({"rgba": (1.0, 0.0, 0.0)}, "rgba"),
        ({"friction": -1.0}, "friction"),
        ({"name": "a/b"}, "name"),
    ],
)
def test_bad_object_specs_are_config_errors(kwargs: dict, message: str) -> None:
    spec = {"name": "box", "shape": "box", "size": (0.1, 0.1, 0.1), "pos": (0.0, 0.0, 0.1), **kwargs}
    with pytest.raises(ConfigError, match=message):
        ObjectSpec(**spec)


def test_duplicate_object_names_and_unknown_bodies_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="unique"):
        build_model("human", (TABLE, TABLE))
    with pytest.raises(ConfigError, match="body"):
        build_model("giraffe")  # type: ignore[arg-type]


def test_reset_places_free_objects_from_options() -> None:
    env = H2LEnv(EnvConfig(embodiment="human", render=TINY, objects=(TABLE, BOTTLE)))
    pose = np.array([0.55, -0.1, 0.83, 0.0, 0.0, -0.4])
    env.reset(seed=0, options={"object_poses": {"bottle": pose}})
    world = geometry.xyzrpy_to_pose(pose)
    expected = geometry.pose_inverse(env.agent.unified_frame) @ world
    np.testing.assert_allclose(env.object_pose("bottle")[:3], expected[:3, 3], atol=1e-9)
    env.reset(seed=0)
    np.testing.assert_allclose(env.data.body(object_body_name("bottle")).xpos, BOTTLE.pos, atol=1e-9)
    for bad in ({"table": pose}, {"bottle": pose[:5]}, {"nothing": pose}):
        with pytest.raises(ConfigError, match="object_poses"):
            env.reset(seed=0, options={"object_poses": bad})
    env.close()
