"""Training presets: YAML in ``human2locoman/configs/``, composed with ``extends``.

A preset ``NAME`` is the file ``presets/NAME.yaml``, or one of the model x family presets that ``presets.yaml``
generates from the building blocks (a file of the same name wins). Its optional ``extends`` key names one or more
presets or blocks (files without ``.yaml``) that are resolved first and deep-merged in order; its own keys come
last. Files whose name starts with ``_`` are building blocks (base, model, stage, task, scale) and are not listed.
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from importlib import resources
from importlib.resources.abc import Traversable
from typing import Any

from human2locoman.config import from_dict
from human2locoman.errors import ConfigError
from human2locoman.training.config import TrainConfig, apply_overrides, load_yaml, train_config

PRESET_PACKAGE = "human2locoman.configs"
PRESET_FOLDER = "presets"
GRID_FILE = "presets.yaml"


@dataclass(frozen=True)
class GridModel:
    """A model of ``presets.yaml``: its policy, stage, scale (the policy's blocks by default) and descriptions."""

    policy: str
    stage: str
    describe: dict[str, str]
    scale: str | None = None


@dataclass(frozen=True)
class GridFamily:
    """A family of ``presets.yaml``: its block, which model description it takes, its title and scale blocks."""

    block: str
    describe: str
    title: str | None = None
    scale: str | None = None


def _folder() -> Traversable:
    return resources.files(PRESET_PACKAGE).joinpath(PRESET_FOLDER)


@functools.cache
def generated() -> dict[str, dict[str, Any]]:
    """The model x family presets of ``presets.yaml``, name -> the mapping a preset file would hold."""
    raw = load_yaml(resources.files(PRESET_PACKAGE).joinpath(GRID_FILE).read_text())
    where = f"{PRESET_PACKAGE}/{GRID_FILE}"
    models = {k: from_dict(GridModel, v, f"{where}:models.{k}") for k, v in raw["models"].items()}
    families = {k: from_dict(GridFamily, v, f"{where}:families.{k}") for k, v in raw["families"].items()}
    presets: dict[str, dict[str, Any]] = {}
    for model_name, model in models.items():
        for family_name, family in families.items():
            name = f"{model_name}-{family_name}"
            extends = ["_base", f"_stage_{model.stage}", family.block, f"_model_{model.policy}"]
            if family.scale:
                extends.append(f"{family.scale}_{model.scale or model.policy}")
            description = model.describe[family.describe] + (f" ({family.title})" if family.title else "")
            presets[name] = {"extends": extends, "description": description, **raw.get("own", {}).get(name, {})}
    return presets


def _files() -> list[str]:
    return [entry.name.removesuffix(".yaml") for entry in _folder().iterdir() if entry.name.endswith(".yaml")]


def list_presets() -> list[str]:
    """Names of the user-facing presets, sorted."""
    return sorted({name for name in _files() if not name.startswith("_")} | set(generated()))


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
        if name in generated():
            return copy.deepcopy(generated()[name])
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
