"""Scripted XR operators that demonstrate the tasks, one per task and body: :func:`make_operator` finds the pair in
:data:`OPERATORS`, which imports its module only then."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from human2locoman.contract import Body
from human2locoman.registry import Registry
from human2locoman.tasks.base import EpisodePlan, Task

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv
    from human2locoman.tasks.operators.rigs import PathOperator

Operator = Callable[[Task, EpisodePlan, "H2LEnv"], "PathOperator"]
"""``(task, plan, env) -> operator``: the demonstrator of ``plan`` in ``env``, after ``env.reset`` with the plan's
object poses; the operator streams XR frames for ``duration_s``."""
OPERATORS: Registry[tuple[str, Body], Operator] = Registry(
    "scripted operator",
    {
        ("toy_collection", "human"): f"{__name__}.toy_collection:toy_collection_operator",
        ("toy_collection", "locoman"): f"{__name__}.toy_collection:toy_collection_operator",
        ("shoe_rack", "human"): f"{__name__}.shoe_rack:shoe_rack_operator",
        ("shoe_rack", "locoman"): f"{__name__}.shoe_rack_robot:shoe_rack_robot_operator",
        ("pouring", "human"): f"{__name__}.pouring:pouring_operator",
        ("pouring", "locoman"): f"{__name__}.pouring_robot:robot_pouring_operator",
        ("scooping", "human"): f"{__name__}.scooping:scooping_operator",
        ("scooping", "locoman"): f"{__name__}.scooping_robot:scooping_robot_operator",
    },
)
"""``(task name, body)`` -> its :data:`Operator`, by ``"module:function"``."""


def make_operator(task: Task, plan: EpisodePlan, env: H2LEnv) -> PathOperator:
    """The scripted demonstrator of ``plan`` for ``task`` in ``env`` (of ``task.body``)."""
    return OPERATORS[task.name, env.config.embodiment](task, plan, env)
