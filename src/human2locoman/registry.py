"""Named things of one kind (tasks, policies, scripted operators): :class:`Registry`."""

from __future__ import annotations

import importlib
from collections.abc import Hashable, Mapping
from typing import Any, Generic, TypeVar

from human2locoman.errors import ConfigError

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


def _label(name: Any) -> str:
    return "/".join(name) if isinstance(name, tuple) else str(name)


class Registry(Generic[K, V]):
    """``name -> entry`` of one ``kind``; an entry is the thing itself or ``"module:attribute"``, imported when
    its name is first asked for (so a name costs no import of the others). ``entries``: all of them."""

    def __init__(self, kind: str, entries: Mapping[K, V | str]) -> None:
        self.kind = kind
        self.entries: dict[K, V | str] = dict(entries)

    def __contains__(self, name: object) -> bool:
        return name in self.entries

    def names(self) -> list[K]:
        return sorted(self.entries)  # type: ignore[type-var]

    def add(self, name: K, entry: V) -> None:
        """Register ``entry`` as ``name`` (it may replace the ``"module:attribute"`` that names it)."""
        known = self.entries.get(name, entry)
        if known is not entry and not isinstance(known, str):
            raise ConfigError(f"{self.kind} '{_label(name)}' is registered twice")
        self.entries[name] = entry

    def __getitem__(self, name: K) -> V:
        if name not in self.entries:
            known = ", ".join(_label(n) for n in self.names())
            raise ConfigError(f"unknown {self.kind} '{_label(name)}' (known: {known})")
        entry = self.entries[name]
        if isinstance(entry, str):
            module, attribute = entry.split(":")
            entry = getattr(importlib.import_module(module), attribute)
            self.entries[name] = entry
        return entry
