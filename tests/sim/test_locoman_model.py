"""The LocoMan MJCF against the robot's facts (DESIGN.md, "The LocoMan robot")."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from human2locoman.control.modes import MODES
from human2locoman.sim.cameras import STEREO_CAMERAS, WRIST_CAMERAS
from human2locoman.sim.robot import (
    ACTUATOR_NAMES,
    EEF_SITES,
    FOOT_SITES,
    GRIPPER_ACTUATORS,
    GRIPPER_JOINTS,
    KNEE_SITES,
    SCENE_XML,
    TOTAL_MASS,
    LocoManRobot,
    robot_layout,
)

LEG_TABLE = {"hip": ((1, 0, 0), (-0.863, 0.863), 23.7), "thigh": ((0, 1, 0), (-0.686, 4.501), 23.7),
             "calf": ((0, 1, 0), (-2.818, -0.888), 35.55)}  # fmt: skip
ARM_TABLE = {
    "right": [((0, 1, 0), (-3.19, 1.74)), ((1, 0, 0), (-2.4, 0.6)), ((0, 0, 1), (-3.15, 3.15))],
    "left": [((0, 1, 0), (-3.19, 1.74)), ((1, 0, 0), (-0.6, 2.4)), ((0, 0, 1), (-3.15, 3.15))],
}


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(SCENE_XML))


def test_total_mass_is_within_one_percent(model: mujoco.MjModel) -> None:
    layout = robot_layout(model)
    mass = float(model.body_mass[layout.robot_bodies].sum())
    assert abs(mass - TOTAL_MASS) <= 0.01 * TOTAL_MASS


def test_leg_joint_axes_limits_and_efforts(model: mujoco.MjModel) -> None:
    for leg in ("FR", "FL", "RR", "RL"):
        for part, (axis, limits, effort) in LEG_TABLE.items():
            joint = model.joint(f"{leg}_{part}_joint")
            np.testing.assert_allclose(joint.axis, axis)
            np.testing.assert_allclose(joint.range, limits)
            np.testing.assert_allclose(model.actuator(f"{leg}_{part}").forcerange, (-effort, effort))


def test_manipulator_joint_axes_limits_and_efforts(model: mujoco.MjModel) -> None:
    for arm, rows in ARM_TABLE.items():
        for i, (axis, limits) in enumerate(rows, start=1):
            joint = model.joint(f"{arm}_manipulator_joint{i}")
            np.testing.assert_allclose(joint.axis, axis)
            np.testing.assert_allclose(joint.range, limits)
            np.testing.assert_allclose(model.actuator(f"{arm}_manipulator{i}").forcerange, (-1.0, 1.0))
    for name in GRIPPER_JOINTS:
        np.testing.assert_allclose(model.joint(name).range, (0.01, 1.8))


def test_offsets_of_the_kinematic_chain(model: mujoco.MjModel) -> None:
    np.testing.assert_allclose(model.body("FR_hip").pos, (0.1881, -0.04675, 0.0))
    np.testing.assert_allclose(model.body("RL_hip").pos, (-0.1881, 0.04675, 0.0))
    np.testing.assert_allclose(model.body("FL_thigh").pos, (0.0, 0.08, 0.0))
    np.testing.assert_allclose(model.body("RR_calf").pos, (0.0, 0.0, -0.213))
    np.testing.assert_allclose(model.body("RR_foot").pos, (0.0, 0.0, -0.213))
    np.testing.assert_allclose(model.body("right_link1").pos, (0.017662, -0.033, -0.182))
    np.testing.assert_allclose(model.body("left_link3").pos, (0.0, 0.0, -0.0531))
    np.testing.assert_allclose(model.body("left_gripper").pos, (0.0, 0.0, -0.086))
    assert model.geom("FR_foot").size[0] == pytest.approx(0.02)


def test_names_actuators_and_integrator(model: mujoco.MjModel) -> None:
    for name in (*FOOT_SITES, *KNEE_SITES, *EEF_SITES, "trunk"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name) >= 0
    assert len(ACTUATOR_NAMES) + len(GRIPPER_ACTUATORS) == model.nu == 20
    assert model.opt.timestep == pytest.approx(0.0025)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    trunk = model.body("trunk").id
    assert model.jnt_type[model.body_jntadr[trunk]] == mujoco.mjtJoint.mjJNT_FREE


def test_stereo_main_camera_and_wrist_cameras(model: mujoco.MjModel) -> None:
    left, right = (model.camera(n) for n in STEREO_CAMERAS)
    assert np.linalg.norm(left.pos - right.pos) == pytest.approx(0.06)
    expected = math.degrees(2.0 * math.atan(math.tan(math.radians(60.0)) * 480.0 / 640.0))
    assert left.fovy[0] == pytest.approx(expected, abs=0.05)
    assert right.fovy[0] == pytest.approx(expected, abs=0.05)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for name in STEREO_CAMERAS:
        optical_axis = -data.cam(name).xmat.reshape(3, 3)[:, 2]
        np.testing.assert_allclose(
            optical_axis, [math.cos(math.radians(40)), 0.0, -math.sin(math.radians(40))], atol=2e-3
        )
    for name in WRIST_CAMERAS.values():
        assert model.body(model.camera(name).bodyid[0]).name.endswith("_gripper")


@pytest.mark.parametrize("mode", MODES)
def test_settled_postures_have_no_self_contact_and_no_penetrating_robot(mode: str) -> None:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    robot = LocoManRobot(model, data)
    robot.reset(mode)
    assert robot.safety.self_collisions(data) == []
    assert data.ncon > 0
    assert all(c.dist > -0.01 for c in data.contact[: data.ncon])


def test_a_robot_never_reset_says_so(model: mujoco.MjModel) -> None:
    robot = LocoManRobot(model, mujoco.MjData(model))
    for call in (robot.step, robot.state, robot.default_command, lambda: robot.set_target(np.zeros(20))):
        with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
            call()
