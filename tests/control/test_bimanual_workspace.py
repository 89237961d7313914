"""The bimanual posture keeps the workspace the tasks' bimanual scenes are built around."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from human2locoman import geometry
from human2locoman.control.modes import BIMANUAL_WORKSPACE
from human2locoman.sim.robot import SCENE_XML, LocoManRobot


def _world_pose(model: mujoco.MjModel, data: mujoco.MjData, kind: str, name: str) -> tuple[np.ndarray, np.ndarray]:
    if kind == "site":
        index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
        return data.site_xpos[index].copy(), data.site_xmat[index].reshape(3, 3).copy()
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    return data.cam_xpos[index].copy(), data.cam_xmat[index].reshape(3, 3).copy()


def test_grippers_and_head_eyes_stay_where_the_task_scenes_expect_them() -> None:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    robot = LocoManRobot(model, data)
    robot.reset("bimanual")
    for _ in range(400):
        robot.step()
    for frame in BIMANUAL_WORKSPACE:
        position, rotation = _world_pose(model, data, frame.kind, frame.name)
        moved = float(np.linalg.norm(position - np.array(frame.position)))
        turned = float(geometry.rotation_angle(geometry.rpy_to_matrix(frame.rpy), rotation))
        assert moved < frame.position_tolerance, f"{frame.name} moved {moved:.3f} m"
        assert turned < frame.angle_tolerance, f"{frame.name} turned {math.degrees(turned):.1f} deg"
