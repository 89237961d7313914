"""Plumbing the benchmark scripts share (imported as ``_common``: scripts run with ``benchmarks/`` on the path)."""

from __future__ import annotations

import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from human2locoman.data import representation
from human2locoman.data.statistics import ModalityStats, Statistics
from human2locoman.embodiments import default_registry
from human2locoman.tasks.collect import Demonstrator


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


RATES_TABLE = ("| mode | demonstration frames/s | idle env frames/s | successes |", "|---|---|---|---|")
"""The header of a demonstration benchmark's table (bench_shoe_rack.py, bench_scooping.py)."""


def machine() -> str:
    """The CPU, core count and Python version, for a section's ``Machine:`` line."""
    return f"{cpu_name()}, {os.cpu_count()} cores (shared), Python {sys.version.split()[0]}"


@dataclass(frozen=True)
class DemonstrationRates:
    """Frames per second of each run's demonstration and of the idle env, and how many demonstrations succeeded."""

    demonstration: list[float]
    idle: list[float]
    successes: int

    def row(self, mode: str, successes: str) -> str:
        """The :data:`RATES_TABLE` row of ``mode``: the median rates and ``successes`` as given."""
        demonstration, idle = statistics.median(self.demonstration), statistics.median(self.idle)
        return f"| {mode} | {demonstration:.0f} | {idle:.0f} | {successes} |"


def demonstration_rates(demonstrator: Demonstrator, runs: int) -> DemonstrationRates:
    """Time ``runs`` demonstrations of ``demonstrator`` (seeds 0, 1, ..., images rendered) and,
    after each, its env stepped as many frames with the reset command (no operator, no mapping)."""
    demonstration, idle, successes = [], [], 0
    for seed in range(runs):
        start = time.perf_counter()
        outcome = demonstrator.run(seed)
        demonstration.append(outcome.steps / (time.perf_counter() - start))
        successes += outcome.result.success
        env = demonstrator.env
        env.reset(seed=seed)
        command = env.default_command()
        start = time.perf_counter()
        for _ in range(outcome.steps):
            env.step(command)
        idle.append(outcome.steps / (time.perf_counter() - start))
    return DemonstrationRates(demonstration, idle, successes)
