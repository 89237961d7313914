"""The one config system: typed dataclasses built strictly from plain mappings, and the checks they validate with.

Every config (training, data, policy, controller) is a dataclass validated in ``__post_init__`` with the checks
below, so that a bad value is one ``ConfigError`` line naming its key. :func:`from_dict` builds one from YAML or
JSON, naming an unknown key with the valid ones; :func:`to_dict` is its inverse, JSON-ready.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from human2locoman.errors import ConfigError

Config = TypeVar("Config")


def check(ok: bool, message: str) -> None:
    """ConfigError(``message``) unless ``ok``."""
    if not ok:
        raise ConfigError(message)


def check_choice(where: str, value: object, choices: tuple[str, ...]) -> None:
    check(value in choices, f"{where} must be one of {', '.join(choices)}, got {value!r}")


def check_int(where: str, value: object, *, allow_zero: bool = False) -> None:
    """A positive integer (or non-negative, ``allow_zero``); booleans are not integers here."""
    ok = isinstance(value, int) and not isinstance(value, bool) and (value >= 0 if allow_zero else value > 0)
    check(ok, f"{where} must be a {'non-negative' if allow_zero else 'positive'} integer, got {value!r}")


def is_number(value: object) -> bool:
    """An int or float, not a boolean."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def check_number(where: str, value: object, low: float, high: float = math.inf) -> None:
    """A number in ``[low, high]``."""
    ok = is_number(value) and low <= float(typing.cast(float, value)) <= high
    check(ok, f"{where} must be a number in [{low}, {high}], got {value!r}")


def check_keys(cls: type[Any], raw: object, where: str) -> Mapping[str, Any]:
    """``raw`` as a mapping whose keys are all fields of dataclass ``cls``; ConfigError naming the first other one."""
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{where or 'config'} must be a mapping, got {type(raw).__name__}")
    names = [f.name for f in dataclasses.fields(cls)]
    for key in raw:
        if key not in names:
            path = f"{where}.{key}" if where else str(key)
            of = f" of {where}" if where else ""
            raise ConfigError(f"unknown config key '{path}' (valid keys{of}: {', '.join(names)})")
    return raw


def from_dict(cls: type[Config], raw: object, where: str = "") -> Config:
    """Dataclass ``cls`` from the mapping ``raw`` (``where``: its dotted key, for messages).

    A nested dataclass field is built the same way (or by its class's own ``from_dict(raw, where)`` where it has
    one), a list given for a tuple field becomes a tuple, any other value is copied. Raises ConfigError naming an
    unknown key, or a value of the wrong type that ``cls`` cannot take.
    """
    raw = check_keys(cls, raw, where)
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, Any] = {}
    for key, value in raw.items():
        path = f"{where}.{key}" if where else str(key)
        hint = hints[key]
        if isinstance(hint, type) and dataclasses.is_dataclass(hint):
            build = getattr(hint, "from_dict", None)
            kwargs[key] = build(value, path) if build else from_dict(hint, value, path)
        elif isinstance(value, list) and _is_tuple(hint):
            kwargs[key] = tuple(value)
        else:
            kwargs[key] = copy.deepcopy(value)
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise ConfigError(f"{where or cls.__name__}: {exc}") from None


def to_dict(config: object) -> dict[str, Any]:
    """A plain, JSON/YAML-ready mapping of dataclass ``config`` (tuples as lists, paths as strings);
    ``from_dict(type(config), to_dict(config)) == config``. A nested config with its own ``to_dict`` uses it."""
    return {f.name: _plain(getattr(config, f.name)) for f in dataclasses.fields(typing.cast(Any, config))}


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        own = getattr(value, "to_dict", None)
        return own() if own else to_dict(value)
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return copy.deepcopy(value)


def _is_tuple(hint: Any) -> bool:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        return any(_is_tuple(arg) for arg in typing.get_args(hint))
    return typing.get_origin(hint) is tuple
