"""Task names -> classes and their bundled configs (``configs/tasks/<name>.yaml``), or a user's own YAML."""

from __future__ import annotations

from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from human2locoman.errors import ConfigError
from human2locoman.registry import Registry
from human2locoman.tasks.base import Task
from human2locoman.tasks.pouring import Pouring
from human2locoman.tasks.scooping import Scooping
from human2locoman.tasks.shoe_rack import ShoeRack
from human2locoman.tasks.toy_collection import ToyCollection

TASKS: Registry[str, Callable[[dict[str, Any], str, str, str], Task]] = Registry(
    "task", {"toy_collection": ToyCollection, "shoe_rack": ShoeRack, "pouring": Pouring, "scooping": Scooping}
)
OBJECT_SETS = ("robot", "human", "ood")


def task_names() -> list[str]:
    return TASKS.names()


def load_config(name: str, path: str | Path | None = None) -> dict[str, Any]:
    """The task's config: ``path`` when given, else the bundled ``configs/tasks/<name>.yaml``."""
    TASKS[name]  # a known task
    try:
        if path is None:
            text = resources.files("human2locoman.configs").joinpath("tasks", f"{name}.yaml").read_text()
            where = f"configs/tasks/{name}.yaml"
        else:
            text, where = Path(path).read_text(), str(path)
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the task config ({exc.strerror})") from None
    try:
        config = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{where}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(config, dict):
        raise ConfigError(f"{where}: expected a mapping at the top level")
    return config


def make_task(
    name: str, body: str, mode: str, object_set: str | None = None, config_path: str | Path | None = None
) -> Task:
    """Task ``name`` for ``body`` (``human`` | ``locoman``) in ``mode``; the object set defaults to the
    embodiment's (``human`` for human data, ``robot`` for robot data)."""
    chosen = object_set or ("human" if body == "human" else "robot")
    if chosen not in OBJECT_SETS:
        raise ConfigError(f"object set must be one of {', '.join(OBJECT_SETS)}, got {chosen!r}")
    config = load_config(name, config_path)
    task: Task = TASKS[name](config, body, mode, chosen)
    return task
