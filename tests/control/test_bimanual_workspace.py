"""The bimanual posture keeps the workspace the tasks' bimanual scenes are built around, which a posture reared
up on the hind feet could not."""

from __future__ import annotations

import itertools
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


def test_rearing_on_the_hind_feet_cannot_keep_the_workspace() -> None:
    """With the trunk as the head eyes' tolerance allows (up to 5 cm higher, pitched +-5 deg), no hind-leg
    configuration with its knee above the ground puts the foot on the ground under the centre of mass: the
    nearest stays over 10 cm behind it."""
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    robot = LocoManRobot(model, data)
    robot.reset("bimanual")
    lay = robot.layout
    sitting = data.qpos.copy()
    pitch = geometry.matrix_to_rpy(data.xmat[lay.trunk_body].reshape(3, 3))[1]
    leg, foot, knee = lay.joint_qpos[lay.leg_joints(2)], lay.foot_sites[2], lay.knee_sites[2]
    ranges = [
        np.linspace(low, high, n)
        for (low, high), n in zip(lay.joint_range[lay.leg_joints(2)], (7, 60, 30), strict=True)
    ]
    tilt = math.radians(5.0)
    for lift, turn in ((0.0, -tilt), (0.05, -tilt), (0.05, tilt)):
        nearest = -np.inf
        for joints in itertools.product(*ranges):
            data.qpos[:] = sitting
            data.qpos[lay.base_qpos + 2] += lift
            data.qpos[lay.base_qpos + 3 : lay.base_qpos + 7] = geometry.rpy_to_quat([0.0, pitch + turn, 0.0])
            data.qpos[leg] = joints
            mujoco.mj_kinematics(model, data)
            standing = 0.015 <= data.site_xpos[foot][2] <= 0.03 and data.site_xpos[knee][2] >= 0.012
            if standing:
                nearest = max(nearest, float(data.site_xpos[foot][0] - robot_com(model, data, lay)[0]))
        assert -0.3 < nearest < -0.10, (lift, turn, nearest)
