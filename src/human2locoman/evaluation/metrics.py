"""The paper's metrics over rollouts (Sec. IV-B): success rate, task score and per-substep success.

Success rate: successful rollouts / rollouts, with its Wilson 95 % score interval (a few dozen rollouts
leave a wide one: 12/24 is 31-69 %). Task score: one point per completed substep plus one for the
whole task, summed over the rollouts (the paper's TS), reported with its maximum and as a mean per
rollout. Per-substep success: the share of rollouts that completed each substep.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from human2locoman.errors import ConfigError
from human2locoman.evaluation.rollout import RolloutRecord

WILSON_Z = 1.959964
"""The standard normal quantile of a two-sided 95 % interval."""


def wilson_interval(successes: int, trials: int, z: float = WILSON_Z) -> tuple[float, float]:
    """The Wilson score interval ``(low, high)`` of a success rate ``successes / trials`` ((0, 1) for no trials)."""
    if not 0 <= successes <= trials:
        raise ConfigError(f"wilson_interval: need 0 <= successes <= trials, got {successes} of {trials}")
    if trials == 0:
        return 0.0, 1.0
    p, z2 = successes / trials, z * z
    centre = (p + z2 / (2 * trials)) / (1 + z2 / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z2 / (4 * trials * trials)) / (1 + z2 / trials)
    return max(0.0, centre - half), min(1.0, centre + half)


def format_rate(successes: int, trials: int) -> str:
    """``50% (12/24; 31-69%)``: the rate, the counts and the Wilson 95 % interval (``-`` for no trials)."""
    if not trials:
        return "-"
    low, high = wilson_interval(successes, trials)
    return f"{100 * successes / trials:.0f}% ({successes}/{trials}; {100 * low:.0f}-{100 * high:.0f}%)"


@dataclass(frozen=True)
class SplitMetrics:
    """Metrics of one checkpoint on one split; ``substep_counts[name]`` rollouts that completed it."""

    rollouts: int
    successes: int
    task_score: int
    max_task_score: int
    substep_counts: dict[str, int]
    seeds: tuple[int, ...]

    @property
    def success_rate(self) -> float:
        return self.successes / self.rollouts if self.rollouts else 0.0

    @property
    def wilson95(self) -> tuple[float, float]:
        """The success rate's Wilson 95 % interval."""
        return wilson_interval(self.successes, self.rollouts)

    @property
    def mean_task_score(self) -> float:
        return self.task_score / self.rollouts if self.rollouts else 0.0

    @property
    def substep_success(self) -> dict[str, float]:
        """Share of rollouts that completed each substep (0 for no rollouts)."""
        return {name: (count / self.rollouts if self.rollouts else 0.0) for name, count in self.substep_counts.items()}

    def to_dict(self) -> dict[str, Any]:
        return {
            "rollouts": self.rollouts,
            "successes": self.successes,
            "success_rate": self.success_rate,
            "wilson95": list(self.wilson95),
            "task_score": self.task_score,
            "max_task_score": self.max_task_score,
            "mean_task_score": self.mean_task_score,
            "substep_counts": dict(self.substep_counts),
            "substep_success": self.substep_success,
            "seeds": list(self.seeds),
        }


def summarize(records: Sequence[RolloutRecord], substeps: Sequence[str]) -> SplitMetrics:
    """Metrics of ``records`` (rollouts of one checkpoint on one split) over the task's ``substeps``."""
    for record in records:
        if tuple(record.substeps) != tuple(substeps):
            raise ConfigError(f"rollout {record.index} has substeps {record.substeps}, expected {tuple(substeps)}")
    counts = {name: sum(record.done[i] for record in records) for i, name in enumerate(substeps)}
    return SplitMetrics(
        rollouts=len(records),
        successes=sum(record.success for record in records),
        task_score=sum(record.score for record in records),
        max_task_score=len(records) * (len(substeps) + 1),
        substep_counts=counts,
        seeds=tuple(record.seed for record in records),
    )
