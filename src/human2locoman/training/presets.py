"""Training presets: YAML files in ``human2locoman/configs/presets/``, composed with ``extends``.

A preset ``NAME`` is the file ``NAME.yaml``. Its optional ``extends`` key names one or more other files
(without ``.yaml``) that are resolved first and deep-merged in order; the file's own keys come last.
Files whose name starts with ``_`` are building blocks (model, stage, task) and are not listed.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from importlib import resources
from importlib.resources.abc import Traversable
from typing import Any

from human2locoman.errors import ConfigError
from human2locoman.training.config import TrainConfig, apply_overrides, load_yaml, train_config

PRESET_PACKAGE = "human2locoman.configs"
PRESET_FOLDER = "presets"


def _folder() -> Traversable:
    return resources.files(PRESET_PACKAGE).joinpath(PRESET_FOLDER)


def list_presets() -> list[str]:
    """Names of the user-facing presets, sorted."""
    return sorted(
        entry.name.removesuffix(".yaml")
        for entry in _folder().iterdir()
        if entry.name.endswith(".yaml") and not entry.name.startswith("_")
    )


def deep_merge(base: Mapping[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` updated by ``update``; nested mappings merge key by key, anything else is replaced."""
    out = dict(base)
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def _read(name: str) -> dict[str, Any]:
    entry = _folder().joinpath(f"{name}.yaml")
    if not entry.is_file():
        close = [p for p in list_presets() if name.split("-")[0] in p][:8]
        hint = f" (did you mean: {', '.join(close)}?)" if close else ""
        raise ConfigError(f"unknown preset '{name}'{hint}; `h2l train --list-presets` lists them")
    data = load_yaml(entry.read_text()) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"preset '{name}': expected a mapping at top level")
    return data


def resolve(name: str, _chain: tuple[str, ...] = ()) -> dict[str, Any]:
    """The preset ``name`` as a plain mapping, with every ``extends`` applied."""
    if name in _chain:
        raise ConfigError(f"preset '{name}': circular extends ({' -> '.join((*_chain, name))})")
    data = _read(name)
    parents = data.pop("extends", None) or []
    if isinstance(parents, str):
        parents = [parents]
    merged: dict[str, Any] = {}
    for parent in parents:
        merged = deep_merge(merged, resolve(str(parent), (*_chain, name)))
    return deep_merge(merged, data)


def load_preset(name: str, overrides: Iterable[str] = ()) -> TrainConfig:
    """The validated ``TrainConfig`` of preset ``name`` with ``--set`` style ``overrides`` applied."""
    return train_config(apply_overrides(resolve(name), overrides))


def describe(name: str) -> str:
    """One line: the preset's ``description`` (or its model name)."""
    data = resolve(name)
    return str(data.get("description") or data.get("model", {}).get("name", ""))
