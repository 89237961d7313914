"""Shared helpers of the task tests: image-less task scenes, a scripted demonstration as ``h2l collect scripted``
runs it (without images), and teleporting a free object."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import pytest

from human2locoman import geometry
from human2locoman.sim.env import EnvConfig, H2LEnv
from human2locoman.sim.scene import object_body_name
from human2locoman.tasks.base import Task, TaskResult
from human2locoman.tasks.operators import make_operator
from human2locoman.tasks.registry import make_task
from human2locoman.teleop.mapping import HumanMapper, RobotMapper
from human2locoman.teleop.robots import EnvRobot
from human2locoman.teleop.xr import UnifiedFrame

Scenes = Callable[[str, str, str], tuple[Task, H2LEnv]]
Teleport = Callable[..., None]
OBJECT_SETS = ("robot", "human", "ood")


@dataclass
class Demonstration:
    """One scripted demonstration: its score, its operator and the ``(T, 20)`` commands the robot accepted."""

    result: TaskResult
    operator: Any
    commands: np.ndarray


def demonstration(task: Task, env: H2LEnv, seed: int) -> Demonstration:
    """The demonstration of ``seed`` as ``Demonstrator.run`` drives it (XR frame -> unified frame -> eq. 3 for the
    human, eq. 1 for LocoMan -> EnvRobot), without images."""
    plan = task.sample_episode(seed)
    robot = EnvRobot(env, plan.object_poses)
    robot.reset(seed)
    operator = make_operator(task, plan, env)
    mapper: Any = HumanMapper() if env.config.embodiment == "human" else RobotMapper(task.mode)  # type: ignore[arg-type]
    first = operator.frame(0.0)
    unified = UnifiedFrame.from_head(first.head)
    mapper.reset(robot.default_command(), unified.apply(first))
    monitor, commands = task.monitor(), []
    for k in range(int(np.ceil(operator.duration_s * env.config.fps))):
        robot.step(mapper(unified.apply(operator.frame(k / env.config.fps))), images=False)
        commands.append(robot.accepted_command())
        monitor.update(*task.conditions(env, plan))
    return Demonstration(monitor.result(), operator, np.array(commands))


@pytest.fixture
def demonstrate() -> Callable[[Task, H2LEnv, int], Demonstration]:
    """:func:`demonstration`: ``demonstrate(task, env, seed)``."""
    return demonstration


def full_demonstration(task: Task, env: H2LEnv, seed: int) -> Demonstration:
    """:func:`demonstration` of ``seed``, checked: every substep done, one after the other, and the same seed
    repeats the same commands and scores."""
    done = demonstration(task, env, seed)
    result = done.result
    assert result.success and result.score == len(task.substeps) + 1, result.explanation
    flags = result.flags.astype(int)
    assert np.all(np.diff(flags, axis=0) >= 0) and np.all(np.diff(flags.argmax(axis=0)) > 0), "one after the other"
    again = demonstration(task, env, seed)
    assert np.array_equal(again.result.flags, result.flags) and np.array_equal(again.commands, done.commands)
    return done


@pytest.fixture
def demonstrate_fully() -> Callable[[Task, H2LEnv, int], Demonstration]:
    """:func:`full_demonstration`: ``demonstrate_fully(task, env, seed)``."""
    return full_demonstration


def object_set_names(task: str, mode: str) -> tuple[set[str], ...]:
    """The names of the human's ``robot``, ``human`` and ``ood`` object sets' items for ``task`` in ``mode``."""
    return tuple({item.name for item in make_task(task, "human", mode, object_set=s).items} for s in OBJECT_SETS)  # type: ignore[attr-defined]


@pytest.fixture
def set_names() -> Callable[[str, str], tuple[set[str], ...]]:
    """:func:`object_set_names`: ``set_names(task, mode)``."""
    return object_set_names


@pytest.fixture(scope="module")
def scenes() -> Iterator[Scenes]:
    """``scenes(task, body, mode)``: the task and an image-less env of it, made once per module and closed after."""
    made: dict[tuple[str, str, str], tuple[Task, H2LEnv]] = {}

    def get(name: str, body: str, mode: str) -> tuple[Task, H2LEnv]:
        if (name, body, mode) not in made:
            task = make_task(name, body, mode)
            made[name, body, mode] = task, H2LEnv(EnvConfig.quick(body, mode, objects=task.objects()), render_mode=None)
        return made[name, body, mode]

    yield get
    for _, env in made.values():
        env.close()


def teleport_object(
    env: H2LEnv, name: str, position: np.ndarray, rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
) -> None:
    """Put free object ``name`` at world ``position (3,)``, ``rpy``, at rest."""
    joint = env.model.joint(f"{object_body_name(name)}/free")
    address, dof = env.model.jnt_qposadr[joint.id], env.model.jnt_dofadr[joint.id]
    env.data.qpos[address : address + 3] = position
    env.data.qpos[address + 3 : address + 7] = geometry.rpy_to_quat(rpy)
    env.data.qvel[dof : dof + 6] = 0.0
    mujoco.mj_forward(env.model, env.data)


@pytest.fixture
def teleport() -> Teleport:
    """:func:`teleport_object`: ``teleport(env, name, position, rpy=(0, 0, 0))``."""
    return teleport_object
