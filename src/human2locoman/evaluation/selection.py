"""Choosing a run's checkpoint by closed-loop success: a few seeded rollouts of each kept checkpoint.

Validation loss did not predict success on these tasks (docs/cpu-recipe.md), so a run that keeps its
checkpoints (``keep_checkpoints``) can be judged where it matters: every candidate drives the same
``rollouts`` episodes of the ``select`` split (in distribution, seeds disjoint from the evaluation's), and
the latest checkpoint whose successes are within ``margin`` of the most successful's is chosen. The margin
is there because the learning curves still rise where the runs end and a handful of rollouts cannot tell one
success apart from noise: with 8 rollouts a step at 4/8 cannot be told from one at 3/8, and the quick
experiment's earlier step that won by one (4/8 against 3/8) then made 1/24 (docs/cpu-recipe.md). The successes
by step are also the run's learning curve.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from human2locoman import atomic
from human2locoman.errors import ConfigError, DataError
from human2locoman.evaluation.evaluate import run_rollouts
from human2locoman.evaluation.rollout import SELECT, RolloutConfig, RolloutJob, rollout_seeds

SELECTION_FILE = "selection.json"


@dataclass(frozen=True)
class Selection:
    """The chosen checkpoint's ``step`` and, per candidate step, its successes and task score on ``rollouts``
    rollouts of the ``select`` split of base seed ``seed``; ``margin``: how many successes below the most a later
    step may have and still be chosen."""

    step: int
    rollouts: int
    seed: int
    successes: dict[int, int]
    scores: dict[int, int]
    margin: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "rollouts": self.rollouts,
            "seed": self.seed,
            "margin": self.margin,
            "successes": {str(k): v for k, v in sorted(self.successes.items())},
            "scores": {str(k): v for k, v in sorted(self.scores.items())},
        }

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any], where: str) -> Selection:
        try:
            return cls(
                step=int(raw["step"]),
                rollouts=int(raw["rollouts"]),
                seed=int(raw["seed"]),
                successes={int(k): int(v) for k, v in raw["successes"].items()},
                scores={int(k): int(v) for k, v in raw["scores"].items()},
                margin=int(raw.get("margin", 0)),  # files from before the margin
            )
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise DataError(where, f"not a checkpoint selection ({exc!r})") from None


def select_checkpoint(
    candidates: Mapping[int, Path],
    rollout: RolloutConfig,
    rollouts: int,
    seed: int,
    margin: int = 0,
    workers: int = 1,
    progress: bool = False,
) -> Selection:
    """Roll out every candidate (step -> checkpoint directory) on the same ``select`` episodes; the chosen step
    (:func:`choose_step`)."""
    if not candidates:
        raise ConfigError("checkpoint selection: no candidate checkpoints (train with keep_checkpoints: true)")
    if rollouts < 1:
        raise ConfigError(f"checkpoint selection: rollouts must be >= 1, got {rollouts}")
    if margin < 0:
        raise ConfigError(f"checkpoint selection: margin must be >= 0, got {margin}")
    seeds = rollout_seeds(seed, SELECT, rollouts)
    jobs = [
        RolloutJob(str(step), path, SELECT, index, episode_seed)
        for step, path in sorted(candidates.items())
        for index, episode_seed in enumerate(seeds)
    ]
    records = run_rollouts(jobs, rollout, workers, progress)
    successes = {step: sum(r.success for r in records if r.label == str(step)) for step in candidates}
    scores = {step: sum(r.score for r in records if r.label == str(step)) for step in candidates}
    return Selection(choose_step(successes, margin), rollouts, seed, successes, scores, margin)


def choose_step(successes: Mapping[int, int], margin: int) -> int:
    """The latest step whose successes are at least the most successful step's minus ``margin``."""
    most = max(successes.values())
    return max(step for step, done in successes.items() if done >= most - margin)


def write_selection(selection: Selection, run_dir: Path) -> None:
    atomic.write_text(run_dir / SELECTION_FILE, json.dumps(selection.to_dict(), indent=1) + "\n")


def read_selection(run_dir: Path) -> Selection | None:
    """The run's selection (``selection.json``), or None where none was made."""
    path = run_dir / SELECTION_FILE
    if not path.exists():
        return None
    try:
        raw = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise DataError(path, f"not valid JSON ({exc.msg} at line {exc.lineno})") from None
    return Selection.from_dict(raw, str(path))
