"""The one config system: strict ``from_dict``, its inverse ``to_dict`` and the checks, each a one-line error."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pytest

from human2locoman.config import check_choice, check_int, check_number, from_dict, to_dict
from human2locoman.errors import ConfigError


@dataclass(frozen=True)
class Inner:
    sizes: tuple[int, ...] = (1, 2)
    path: Path | None = None

    def __post_init__(self) -> None:
        check_int("inner.sizes[0]", self.sizes[0])


@dataclass(frozen=True)
class Outer:
    inner: Inner = field(default_factory=Inner)
    name: str = "a"
    rate: float = 0.5


def test_from_dict_nests_makes_tuples_and_round_trips() -> None:
    config = from_dict(Outer, {"inner": {"sizes": [3, 4], "path": Path("/x")}, "rate": 1})
    assert config == Outer(Inner((3, 4), Path("/x")), "a", 1)
    assert to_dict(config) == {"inner": {"sizes": [3, 4], "path": "/x"}, "name": "a", "rate": 1}
    assert from_dict(Outer, to_dict(Outer())) == Outer()


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"nme": "b"}, "unknown config key 'nme' (valid keys: inner, name, rate)"),
        ({"inner": {"size": [1]}}, "unknown config key 'inner.size' (valid keys of inner: sizes, path)"),
        ({"inner": [1]}, "inner must be a mapping, got list"),
        ({"inner": {"sizes": [0]}}, "inner.sizes[0] must be a positive integer, got 0"),
    ],
)
def test_errors_are_one_line_naming_the_key(raw: dict, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        from_dict(Outer, raw)
    assert str(info.value) == message


def test_checks() -> None:
    check_choice("x", "a", ("a", "b"))
    check_int("n", 0, allow_zero=True)
    check_number("p", 1, 0.0, 1.0)
    for bad in (
        lambda: check_choice("x", "c", ("a", "b")),
        lambda: check_int("n", True),
        lambda: check_number("p", 2, 0, 1),
    ):
        with pytest.raises(ConfigError):
            bad()
