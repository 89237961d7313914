"""Scripted XR operators that demonstrate the tasks: ``make_operator(task, plan, env)`` by task name."""

from __future__ import annotations

from typing import Any

from human2locoman.errors import ConfigError


def make_operator(task: Any, plan: Any, env: Any) -> Any:
    """The scripted demonstrator (a ``ScriptedOperator`` with ``duration_s``) of ``plan`` for ``task`` in ``env``."""
    if task.name == "toy_collection":
        from human2locoman.tasks.operators.toy_collection import toy_collection_operator

        return toy_collection_operator(task, plan, env)
    if task.name == "shoe_rack":
        from human2locoman.tasks.operators.shoe_rack import shoe_rack_operator

        return shoe_rack_operator(task, plan, env)
    if task.name == "pouring":
        from human2locoman.tasks.operators.pouring import pouring_operator

        return pouring_operator(task, plan, env)
    if task.name == "scooping":
        from human2locoman.tasks.operators.scooping import scooping_operator

        return scooping_operator(task, plan, env)
    raise ConfigError(f"task {task.name!r} has no scripted operator yet")
