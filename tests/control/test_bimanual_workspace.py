"""The bimanual posture keeps the workspace the tasks' bimanual scenes are built around, kneeling on the hind
shins with the front legs free."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from human2locoman import geometry
from human2locoman.control.kinematics import robot_com
from human2locoman.control.modes import BIMANUAL_WORKSPACE
from human2locoman.sim.robot import SCENE_XML, LocoManRobot


def _world_pose(model: mujoco.MjModel, data: mujoco.MjData, kind: str, name: str) -> tuple[np.ndarray, np.ndarray]:
    if kind == "site":
        index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
        return data.site_xpos[index].copy(), data.site_xmat[index].reshape(3, 3).copy()
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    return data.cam_xpos[index].copy(), data.cam_xmat[index].reshape(3, 3).copy()


def _settled_bimanual() -> LocoManRobot:
    """The robot alone after ``reset("bimanual")`` and one simulated second of holding still."""
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    robot = LocoManRobot(model, data)
    robot.reset("bimanual")
    for _ in range(400):
        robot.step()
    return robot


def test_grippers_and_head_eyes_stay_where_the_task_scenes_expect_them() -> None:
    robot = _settled_bimanual()
    model, data = robot.model, robot.data
    for frame in BIMANUAL_WORKSPACE:
        position, rotation = _world_pose(model, data, frame.kind, frame.name)
        moved = float(np.linalg.norm(position - np.array(frame.position)))
        turned = float(geometry.rotation_angle(geometry.rpy_to_matrix(frame.rpy), rotation))
        assert moved < frame.position_tolerance, f"{frame.name} moved {moved:.3f} m"
        assert turned < frame.angle_tolerance, f"{frame.name} turned {math.degrees(turned):.1f} deg"


def test_bimanual_kneels_on_the_hind_shins_with_the_centre_of_mass_over_them() -> None:
    robot = _settled_bimanual()
    model, data = robot.model, robot.data
    lay = robot.layout
    front, hind = data.site_xpos[lay.foot_sites[:2]], data.site_xpos[lay.foot_sites[2:]]
    knees = data.site_xpos[lay.knee_sites[2:]]
    assert np.all(front[:, 2] > 0.1), "the front legs are off the ground"
    assert np.all(hind[:, 2] < 0.03) and np.all(knees[:, 2] < 0.03), "hind knees and feet on the ground"
    com = robot_com(model, data, lay)
    assert knees[:, 0].max() < com[0] < hind[:, 0].min(), "centre of mass between the hind knees and feet"
    assert hind[:, 1].min() < com[1] < hind[:, 1].max()
    pitch = geometry.matrix_to_rpy(data.xmat[lay.trunk_body].reshape(3, 3))[1]
    assert math.degrees(pitch) < -30.0, "the trunk is reared up"
