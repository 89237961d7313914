"""The scripted scooping demonstrator: grasps the compound shovel, scoops, dumps and puts it back through the
human's teleoperation path (eq. 3)."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman import geometry
from human2locoman.errors import ConfigError
from human2locoman.sim.env import EnvConfig, H2LEnv
from human2locoman.tasks.base import TaskResult
from human2locoman.tasks.operators import make_operator
from human2locoman.tasks.operators.motion import HandPath
from human2locoman.tasks.operators.scooping import ToolRig, handle_grasp
from human2locoman.tasks.registry import make_task
from human2locoman.tasks.scooping import Scooping
from human2locoman.teleop.mapping import HumanMapper
from human2locoman.teleop.robots import EnvRobot
from human2locoman.teleop.xr import UnifiedFrame


@pytest.fixture(scope="module")
def scenes():  # type: ignore[no-untyped-def]
    """Human scooping tasks and image-less envs by mode, closed after the module."""
    made: dict[str, tuple[Scooping, H2LEnv]] = {}

    def get(mode: str) -> tuple[Scooping, H2LEnv]:
        if mode not in made:
            task = make_task("scooping", "human", mode)
            assert isinstance(task, Scooping)
            made[mode] = task, H2LEnv(EnvConfig.quick("human", mode, objects=task.objects()), render_mode=None)
        return made[mode]

    yield get
    for _, env in made.values():
        env.close()


def demonstrate(task: Scooping, env: H2LEnv, seed: int) -> TaskResult:
    """One demonstration as ``h2l collect scripted`` runs it (XR frame -> unified frame -> eq. 3 -> env)."""
    plan = task.sample_episode(seed)
    robot = EnvRobot(env, plan.object_poses)
    robot.reset(seed)
    operator = make_operator(task, plan, env)
    mapper = HumanMapper()
    first = operator.frame(0.0)
    unified = UnifiedFrame.from_head(first.head)
    mapper.reset(robot.default_command(), unified.apply(first))
    monitor = task.monitor()
    for k in range(int(np.ceil(operator.duration_s * env.config.fps))):
        robot.step(mapper(unified.apply(operator.frame(k / env.config.fps))), images=False)
        monitor.update(*task.conditions(env, plan))
    return monitor.result()


@pytest.mark.parametrize(("mode", "seed"), [("unimanual-right", 1), ("unimanual-left", 203)])
def test_operator_grasps_scoops_dumps_and_puts_the_shovel_back(scenes, mode: str, seed: int) -> None:  # type: ignore[no-untyped-def]
    task, env = scenes(mode)
    result = demonstrate(task, env, seed)
    assert result.success and result.score == len(task.substeps) + 1, result.explanation
    flags = result.flags.astype(int)
    assert np.all(np.diff(flags, axis=0) >= 0) and np.all(np.diff(flags.argmax(axis=0)) > 0)  # one after the other
    assert np.array_equal(demonstrate(task, env, seed).flags, result.flags)  # the same seed, the same episode


def test_tool_rig_turns_the_hand_about_the_grasp_point(scenes) -> None:  # type: ignore[no-untyped-def]
    _, env = scenes("unimanual-right")
    env.reset(seed=0)
    turns = HandPath().add(0.0, np.zeros(3), False).hold(2.0).add(1.0, np.array([0.5, 0.0, 0.0]), False)
    rig = ToolRig(env, {"right": (1.57, 0.028)}, np.array([1.0, 0.0, 0.0]), turns)
    point = rig.rest("right") + np.array([0.1, 0.0, -0.1])
    flat, rolled = rig.wrist("right", point, 2.0), rig.wrist("right", point, 5.0)  # the pinch has turned by 2 s
    assert geometry.rotation_angle(flat[:3, :3], rolled[:3, :3]) == pytest.approx(0.5, abs=1e-6)
    in_hand = [geometry.transform_points(geometry.pose_inverse(pose), point[None])[0] for pose in (flat, rolled)]
    assert np.allclose(in_hand[0], in_hand[1])  # the grasp point stays where it is in the hand


def test_the_grasp_needs_a_handled_shovel() -> None:
    task = make_task("scooping", "human", "unimanual-right", object_set="robot")
    assert isinstance(task, Scooping)
    assert np.linalg.norm(handle_grasp(task.shovels[0])[:2]) < task.grasp_distance
    bare = make_task("scooping", "human", "unimanual-right")
    plain = bare.shovels[0].__class__(name="plank", shape="box", size=(0.08, 0.03, 0.005))
    with pytest.raises(ConfigError, match="plank"):
        handle_grasp(plain)
