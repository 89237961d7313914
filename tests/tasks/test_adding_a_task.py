"""docs/architecture.md, "How to add ... A task", followed once: a task class, its YAML, one line in ``TASKS`` and
one line per body in ``OPERATORS`` are all that ``h2l collect scripted`` needs for a new task."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from human2locoman.cli import main
from human2locoman.contract import BODIES
from human2locoman.data.episode import read_episode
from human2locoman.tasks.operators import OPERATORS
from human2locoman.tasks.operators.toy_collection import toy_collection_operator
from human2locoman.tasks.registry import TASKS, load_config, task_names
from human2locoman.tasks.toy_collection import ToyCollection


class ToyTidy(ToyCollection):
    """The walk-through's new task: toy collection under its own name and from its own YAML."""

    name = "toy_tidy"


@pytest.fixture
def toy_tidy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """``toy_tidy`` registered as the page says; its YAML (the bundled toy collection's) in a file of its own."""
    monkeypatch.setitem(TASKS.entries, ToyTidy.name, ToyTidy)
    for body in BODIES:
        monkeypatch.setitem(OPERATORS.entries, (ToyTidy.name, body), toy_collection_operator)
    config = load_config("toy_collection")
    path = tmp_path / "toy_tidy.yaml"
    path.write_text(yaml.safe_dump(config))
    return path


def test_a_task_added_as_the_architecture_page_says_is_collected_by_h2l(toy_tidy: Path, tmp_path: Path) -> None:
    assert ToyTidy.name in task_names()
    out = tmp_path / "episodes"
    argv = ["collect", "scripted", "--task", ToyTidy.name, "--task-config", str(toy_tidy), "--embodiment",
            "locoman", "--episodes", "1", "--out", str(out), "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    [episode] = out.glob("episode_*.hdf5")
    recorded = read_episode(episode)
    assert recorded.metadata["task"] == ToyTidy.name and recorded.metadata["success"] == 1
