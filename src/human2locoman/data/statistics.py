"""Per-embodiment, per-modality normalisation statistics (mean / std), stored as JSON.

Statistics are fitted on the training split only, in the learning representation
(``data/representation.py``), with keys named as in a dataset sample: ``obs.body``, ``obs.eef``,
``obs.eef_to_body``, ``obs.gripper``, ``action.body``, ``action.eef``, ``action.gripper``.
Each std is floored at ``std_floor`` (default 1e-2: a constant dimension, such as a fixed rotation
entry or an unused gripper, then maps to ``(x - mean) / 0.01`` instead of dividing by ~0); dimensions
that no training episode of the embodiment uses get mean 0 and std 1.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from human2locoman import atomic
from human2locoman.errors import ConfigError, DataError

DEFAULT_STD_FLOOR = 1e-2
FORMAT = "h2l-statistics"
VERSION = 1


@dataclass(frozen=True)
class ModalityStats:
    """Mean and std ``(D,)`` float32 of one modality, and the number of frames they were fitted on."""

    mean: np.ndarray
    std: np.ndarray
    frames: int

    def normalize(self, values: np.ndarray) -> np.ndarray:
        """``(..., D)`` -> ``(..., D)`` float32, ``(x - mean) / std``."""
        return ((np.asarray(values, dtype=np.float32) - self.mean) / self.std).astype(np.float32)

    def denormalize(self, values: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`normalize`."""
        return (np.asarray(values, dtype=np.float32) * self.std + self.mean).astype(np.float32)


EpisodeVectors = tuple[str, Mapping[str, np.ndarray], Mapping[str, np.ndarray]]
"""``(embodiment, {key: (T, D) values}, {key: (D,) bool mask})`` of one episode."""


class Statistics:
    """``{embodiment: {key: ModalityStats}}`` with the std floor they were fitted with."""

    def __init__(self, by_embodiment: Mapping[str, Mapping[str, ModalityStats]], std_floor: float) -> None:
        self._stats = {e: dict(keys) for e, keys in by_embodiment.items()}
        self.std_floor = float(std_floor)

    @property
    def embodiments(self) -> list[str]:
        return sorted(self._stats)

    def keys(self, embodiment: str) -> list[str]:
        return sorted(self._stats[embodiment])

    def get(self, embodiment: str, key: str) -> ModalityStats:
        try:
            return self._stats[embodiment][key]
        except KeyError:
            raise ConfigError(f"statistics have no entry for embodiment '{embodiment}', key '{key}'") from None

    def normalize(self, embodiment: str, key: str, values: np.ndarray) -> np.ndarray:
        return self.get(embodiment, key).normalize(values)

    def denormalize(self, embodiment: str, key: str, values: np.ndarray) -> np.ndarray:
        return self.get(embodiment, key).denormalize(values)

    @classmethod
    def fit(cls, episodes: Iterable[EpisodeVectors], std_floor: float = DEFAULT_STD_FLOOR) -> Statistics:
        """Fit over all frames of ``episodes``; a dim is fitted if any episode of the embodiment uses it."""
        if not std_floor > 0.0 or not math.isfinite(std_floor):
            raise ConfigError(f"std_floor must be a positive number, got {std_floor}")
        values: dict[str, dict[str, list[np.ndarray]]] = {}
        used: dict[str, dict[str, np.ndarray]] = {}
        for embodiment, vectors, masks in episodes:
            for key, series in vectors.items():
                values.setdefault(embodiment, {}).setdefault(key, []).append(np.asarray(series, dtype=np.float64))
                mask = np.asarray(masks[key], dtype=bool)
                seen = used.setdefault(embodiment, {})
                seen[key] = seen[key] | mask if key in seen else mask.copy()
        stats: dict[str, dict[str, ModalityStats]] = {}
        for embodiment, keys in values.items():
            stats[embodiment] = {}
            for key, series_list in keys.items():
                data = np.concatenate(series_list, axis=0)
                mask = used[embodiment][key]
                mean = np.where(mask, data.mean(axis=0), 0.0)
                std = np.where(mask, np.maximum(data.std(axis=0), std_floor), 1.0)
                stats[embodiment][key] = ModalityStats(
                    mean=mean.astype(np.float32), std=std.astype(np.float32), frames=int(data.shape[0])
                )
        return cls(stats, std_floor)

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": VERSION,
            "std_floor": self.std_floor,
            "embodiments": {
                e: {k: {"mean": s.mean.tolist(), "std": s.std.tolist(), "frames": s.frames} for k, s in keys.items()}
                for e, keys in self._stats.items()
            },
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1, sort_keys=True)

    @classmethod
    def from_dict(cls, raw: Any, source: object = "<statistics>") -> Statistics:
        """Parse :meth:`to_dict` output; a malformed entry raises ``DataError`` naming ``source`` and the key."""
        if not isinstance(raw, Mapping) or raw.get("format") != FORMAT:
            raise DataError(source, f"not a statistics file (expected format '{FORMAT}')")
        if raw.get("version") != VERSION:
            raise DataError(source, f"unsupported statistics version {raw.get('version')!r}", key="version")
        stats: dict[str, dict[str, ModalityStats]] = {}
        embodiments = raw.get("embodiments")
        if not isinstance(embodiments, Mapping):
            raise DataError(source, "missing or malformed", key="embodiments")
        for embodiment, keys in embodiments.items():
            stats[embodiment] = {}
            for key, entry in keys.items():
                where = f"embodiments.{embodiment}.{key}"
                try:
                    mean = np.asarray(entry["mean"], dtype=np.float32)
                    std = np.asarray(entry["std"], dtype=np.float32)
                    frames = int(entry["frames"])
                except (KeyError, TypeError, ValueError) as exc:
                    raise DataError(source, f"malformed entry ({exc})", key=where) from None
                if mean.ndim != 1 or mean.shape != std.shape:
                    raise DataError(source, f"mean {mean.shape} and std {std.shape} must be equal 1-D", key=where)
                if not (np.isfinite(mean).all() and np.isfinite(std).all() and (std > 0).all()):
                    raise DataError(source, "mean/std must be finite and std > 0", key=where)
                stats[embodiment][key] = ModalityStats(mean=mean, std=std, frames=frames)
        return cls(stats, float(raw.get("std_floor", DEFAULT_STD_FLOOR)))

    @classmethod
    def from_json(cls, text: str, source: object = "<statistics>") -> Statistics:
        try:
            raw = json.loads(text)
        except json.JSONDecodeError as exc:
            raise DataError(source, f"not valid JSON ({exc.msg} at line {exc.lineno})") from None
        return cls.from_dict(raw, source)

    def save(self, path: str | Path) -> None:
        """Write atomically (:mod:`human2locoman.atomic`)."""
        atomic.write_text(path, self.to_json())

    @classmethod
    def load(cls, path: str | Path) -> Statistics:
        path = Path(path)
        try:
            text = path.read_text()
        except FileNotFoundError:
            raise DataError(path, "statistics file not found") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise DataError(path, f"cannot read statistics ({exc})") from None
        return cls.from_json(text, source=path)
