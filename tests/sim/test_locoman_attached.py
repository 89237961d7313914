"""LocoManRobot works on a larger model that attaches the robot under a name prefix, beside other objects."""

from __future__ import annotations

import mujoco
import numpy as np

from human2locoman.control.config import RobotConfig
from human2locoman.sim.robot import LOCOMAN_XML, LocoManRobot


def _composed_world() -> mujoco.MjModel:
    world = mujoco.MjSpec()
    world.option.timestep = 0.0025
    world.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    world.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1], name="floor")
    cube = world.worldbody.add_body(name="cube", pos=[0.8, 0.3, 0.03])
    cube.add_freejoint()
    cube.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03] * 3, mass=0.1)
    robot = mujoco.MjSpec.from_file(str(LOCOMAN_XML))
    frame = world.worldbody.add_frame()
    world.attach(robot, prefix="robot/", frame=frame)
    return world.compile()


def test_prefixed_robot_in_a_composed_world_stands_and_tracks() -> None:
    model = _composed_world()
    data = mujoco.MjData(model)
    robot = LocoManRobot(model, data, RobotConfig(prefix="robot/"))
    assert model.nq == 27 + 7
    robot.reset("unimanual-left")
    command = robot.default_command()
    command[3] = 0.1
    robot.set_target(command)
    for _ in range(800):
        robot.step()
    state = robot.state()
    assert abs(state.body[3] - 0.1) < 0.01
    assert state.body_error[0] < 0.005
    cube = model.body("cube").id
    np.testing.assert_allclose(data.xpos[cube][:2], [0.8, 0.3], atol=1e-3)
