"""Shared helpers of the task tests: image-less task scenes, a scripted demonstration as ``h2l collect scripted``
runs it (without images), success over a sample of seeds, and teleporting a free object.

A demonstration is a chaotic physical rollout: which seeds succeed depends on the CPU's floating-point paths
(AMD and Intel differ), how many do should not. So the operator tests ask for at least ``k`` of ``n`` seeds
(:func:`assert_at_least`), ``k / n`` below the operator's measured rate by a margin, and test the properties
that every seed must have (determinism, order of the substeps) on whichever seeds they hold for."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from human2locoman import geometry
from human2locoman.data.episode import write_episode
from human2locoman.data.synthetic import make_episode
from human2locoman.sim.env import EnvConfig, H2LEnv
from human2locoman.sim.scene import object_body_name
from human2locoman.tasks import collect as collect_module
from human2locoman.tasks.base import Task, TaskResult
from human2locoman.tasks.collect import CollectConfig, EpisodeOutcome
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


def assert_at_least(results: Mapping[int, TaskResult], at_least: int) -> list[int]:
    """The seeds of ``results`` (``{seed: result}``) that succeeded, once at least ``at_least`` of them did; the
    message names every failed seed with its explanation."""
    won = [seed for seed, result in results.items() if result.success]
    failed = {seed: result.explanation for seed, result in results.items() if not result.success}
    assert len(won) >= at_least, f"{len(won)}/{len(results)} seeds succeeded, at least {at_least} expected: {failed}"
    return won


@pytest.fixture
def succeed_at_least() -> Callable[[Mapping[int, TaskResult], int], list[int]]:
    """:func:`assert_at_least`: ``succeed_at_least({seed: result}, k)``."""
    return assert_at_least


def in_order(task: Task, result: TaskResult) -> bool:
    """Whether ``result`` did every substep of ``task`` (full score), each first done no earlier than the one
    before and none undone (a clump tipped out of a shovel may land in the bin within the 30 Hz step that tilted
    it, so two substeps can share their first step)."""
    flags = result.flags.astype(int)
    return bool(
        result.success
        and result.score == len(task.substeps) + 1
        and np.all(np.diff(flags, axis=0) >= 0)
        and np.all(np.diff(flags.argmax(axis=0)) >= 0)
    )


def full_demonstrations(task: Task, env: H2LEnv, seeds: Sequence[int], at_least: int) -> list[Demonstration]:
    """:func:`demonstration` of each of ``seeds``, checked: at least ``at_least`` of them do every substep in order
    (:func:`in_order`), and the first seed, whatever its outcome, repeats the same commands and scores. Returns
    the demonstrations that did every substep in order."""
    done = {seed: demonstration(task, env, seed) for seed in seeds}
    ordered = {seed: d for seed, d in done.items() if in_order(task, d.result)}
    failed = {seed: d.result.explanation for seed, d in done.items() if seed not in ordered}
    assert len(ordered) >= at_least, (
        f"{len(ordered)}/{len(seeds)} seeds did every substep in order, at least {at_least} expected: {failed}"
    )
    first = done[seeds[0]]
    again = demonstration(task, env, seeds[0])
    assert np.array_equal(again.result.flags, first.result.flags) and np.array_equal(again.commands, first.commands)
    return list(ordered.values())


@pytest.fixture
def demonstrate_fully() -> Callable[[Task, H2LEnv, Sequence[int], int], list[Demonstration]]:
    """:func:`full_demonstrations`: ``demonstrate_fully(task, env, seeds, at_least)``."""
    return full_demonstrations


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


def staged_outcomes(config: CollectConfig, stage: Path, seeds: list[int]) -> Iterator[EpisodeOutcome]:
    """Successful demonstrations without the simulation: a synthetic episode staged per seed, with the attributes
    ``Demonstrator.run`` gives a scripted one."""
    for seed in seeds:
        episode = make_episode("human_unimanual_right", 4, seed=seed)
        episode.metadata.update({"operator": "scripted", "success": 1, "task_score": 1})
        staged = write_episode(stage / f"staged_{seed}.hdf5", episode)
        result = TaskResult(("grasp",), np.ones((4, 1), dtype=bool), "")
        yield EpisodeOutcome(seed=seed, result=result, steps=4, path=staged)


@pytest.fixture
def fake_demonstrations(monkeypatch: pytest.MonkeyPatch) -> None:
    """``collect`` runs :func:`staged_outcomes` instead of the simulation."""
    monkeypatch.setattr(collect_module, "_outcomes", staged_outcomes)
