"""The registry of tasks, policies and scripted operators: one-line errors naming the known names, lazy entries."""

from __future__ import annotations

import pytest

from human2locoman.errors import ConfigError
from human2locoman.registry import Registry


def test_an_unknown_name_is_one_line_naming_the_known_ones() -> None:
    colours = Registry("colour", {"red": 1, "blue": 2})
    with pytest.raises(ConfigError, match=r"^unknown colour 'green' \(known: blue, red\)$"):
        colours["green"]
    pairs = Registry("operator", {("pour", "human"): 1})
    with pytest.raises(ConfigError, match=r"^unknown operator 'pour/robot' \(known: pour/human\)$"):
        pairs["pour", "robot"]


def test_a_lazy_entry_is_imported_when_asked_for() -> None:
    functions = Registry("function", {"join": "os.path:join"})
    import os.path

    assert functions["join"] is os.path.join
    assert functions.names() == ["join"] and "join" in functions


def test_a_name_registered_twice_is_refused() -> None:
    functions = Registry("function", {"join": "os.path:join"})
    functions.add("join", len)  # replaces the lazy name
    functions.add("join", len)
    with pytest.raises(ConfigError, match="function 'join' is registered twice"):
        functions.add("join", print)
