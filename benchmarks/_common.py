"""Plumbing the benchmark scripts share (imported as ``_common``: scripts run with ``benchmarks/`` on the path)."""

from __future__ import annotations

import platform
from pathlib import Path

import numpy as np

from human2locoman.data import representation
from human2locoman.data.statistics import ModalityStats, Statistics
from human2locoman.embodiments import default_registry


def cpu_name() -> str:
    """The CPU's model name from ``/proc/cpuinfo`` (``platform.processor()`` elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def identity_statistics(embodiment_name: str) -> Statistics:
    """Statistics that leave every proprio and action modality of ``embodiment_name`` as it is (mean 0, std 1)."""
    embodiment = default_registry()[embodiment_name]
    stats = {}
    for kind, layouts in (("obs", embodiment.modalities.proprio), ("action", embodiment.modalities.actions)):
        for layout in layouts:
            dim = representation.learning_dim(layout)
            stats[f"{kind}.{layout.name}"] = ModalityStats(np.zeros(dim, np.float32), np.ones(dim, np.float32), 1)
    return Statistics({embodiment_name: stats}, std_floor=1e-2)
