"""A gripper closed on a small box (3 cm, 50 g) holds it by friction and lifts it."""

from __future__ import annotations

import mujoco
import numpy as np

from human2locoman import geometry
from human2locoman.sim.robot import SCENE_XML, LocoManRobot

BOX_HALF = 0.015


def _scene_with_box() -> mujoco.MjModel:
    """The robot scene plus a free box, weightless (gravity compensated) until the test releases it."""
    spec = mujoco.MjSpec.from_file(str(SCENE_XML))
    body = spec.worldbody.add_body(name="box", pos=[1.5, 0.0, 0.2], gravcomp=1.0)
    body.add_freejoint(name="box")
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[BOX_HALF] * 3, mass=0.05, rgba=[0.2, 0.5, 0.9, 1])
    return spec.compile()


def test_gripper_closes_on_a_box_and_lifts_it() -> None:
    model = _scene_with_box()
    data = mujoco.MjData(model)
    robot = LocoManRobot(model, data)
    robot.reset("unimanual-right")
    command = robot.default_command()
    command[18] = 0.8
    robot.set_target(command)
    for _ in range(200):
        robot.step()
    site = robot.layout.eef_sites[0]
    rotation = data.site_xmat[site].reshape(3, 3)
    centre = data.site_xpos[site].copy()
    box = model.body("box").id
    address = model.jnt_qposadr[model.body_jntadr[box]]
    data.qpos[address : address + 3] = centre
    data.qpos[address + 3 : address + 7] = geometry.matrix_to_quat(rotation)
    command[18] = 0.01
    robot.set_target(command)
    for _ in range(300):
        robot.step()
    model.body_gravcomp[box] = 0.0
    for _ in range(200):
        robot.step()
    held = data.xpos[box].copy()
    assert np.linalg.norm(held - data.site_xpos[site]) < 0.03
    command[8] += 0.06
    robot.set_target(command)
    assert robot.last_report.ok, str(robot.last_report)
    for _ in range(600):
        robot.step()
    lifted = data.xpos[box]
    assert lifted[2] - held[2] > 0.05
    assert np.linalg.norm(lifted - data.site_xpos[site]) < 0.03
    assert robot.state().gripper[0] > 0.1
