"""Checkpoint choice by closed-loop success: its own seeds, its rule, its file."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import pytest

from human2locoman.errors import ConfigError, DataError
from human2locoman.evaluation import selection as sel
from human2locoman.evaluation.rollout import SELECT, RolloutConfig, RolloutJob, RolloutRecord, rollout_seeds
from human2locoman.training.trainer import kept_checkpoints, step_checkpoint

SUBSTEPS = ("grasp", "lift", "place")


def test_select_seeds_are_disjoint_from_the_evaluation_seeds() -> None:
    chosen = set(rollout_seeds(0, SELECT, 200))
    assert len(chosen) == 200
    assert not chosen & set(rollout_seeds(0, "id", 200)) and not chosen & set(rollout_seeds(0, "ood", 200))


def _fake_rollouts(done_by_step: dict[int, list[int]]) -> Callable[..., list[RolloutRecord]]:
    """A ``run_rollouts`` whose rollout i of step s completes ``done_by_step[s][i]`` substeps."""

    def run(jobs: Sequence[RolloutJob], config: RolloutConfig, workers: int, progress: bool) -> list[RolloutRecord]:
        records = []
        for job in jobs:
            done = done_by_step[int(job.label)][job.index]
            completed = tuple(10 * (i + 1) if i < done else None for i in range(len(SUBSTEPS)))
            records.append(RolloutRecord(job.label, job.split, job.index, job.seed, SUBSTEPS, completed, 60, ""))
        return records

    return run


@pytest.mark.parametrize(
    ("done_by_step", "margin", "chosen"),
    [
        ({500: [3, 0], 1000: [3, 3], 1500: [3, 1]}, 0, 1000),  # most successes
        ({500: [3, 2], 1000: [3, 1], 1500: [0, 3]}, 0, 1500),  # tied successes: the later step
        ({500: [3, 3], 1000: [3, 1], 1500: [1, 3]}, 0, 500),  # an earlier step with more wins without a margin
        ({500: [3, 3], 1000: [3, 1], 1500: [1, 3]}, 1, 1500),  # ... but not by more than the margin
        ({500: [3, 3], 1000: [3, 1], 1500: [0, 0]}, 1, 1000),  # a later step further behind is not chosen
    ],
)
def test_the_latest_checkpoint_within_the_margin_of_the_most_successful_is_chosen(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, done_by_step: dict[int, list[int]], margin: int, chosen: int
) -> None:
    monkeypatch.setattr(sel, "run_rollouts", _fake_rollouts(done_by_step))
    candidates = {step: tmp_path / step_checkpoint(step) for step in done_by_step}
    result = sel.select_checkpoint(candidates, RolloutConfig(), rollouts=2, seed=3, margin=margin)
    assert result.step == chosen
    assert result.successes == {s: sum(d == 3 for d in done) for s, done in done_by_step.items()}
    assert result.scores == {s: sum(d + (d == 3) for d in done) for s, done in done_by_step.items()}
    sel.write_selection(result, tmp_path)
    assert sel.read_selection(tmp_path) == result


def test_a_selection_file_without_a_margin_reads_as_margin_0(tmp_path: Path) -> None:
    (tmp_path / sel.SELECTION_FILE).write_text(
        '{"step": 500, "rollouts": 2, "seed": 0, "successes": {"500": 1}, "scores": {"500": 3}}'
    )
    selection = sel.read_selection(tmp_path)
    assert selection is not None and selection.margin == 0 and selection.step == 500


def test_no_candidates_or_rollouts_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="keep_checkpoints"):
        sel.select_checkpoint({}, RolloutConfig(), rollouts=2, seed=0)
    with pytest.raises(ConfigError, match="rollouts must be >= 1"):
        sel.select_checkpoint({500: tmp_path}, RolloutConfig(), rollouts=0, seed=0)
    with pytest.raises(ConfigError, match="margin must be >= 0"):
        sel.select_checkpoint({500: tmp_path}, RolloutConfig(), rollouts=2, seed=0, margin=-1)


def test_a_damaged_selection_file_names_itself(tmp_path: Path) -> None:
    assert sel.read_selection(tmp_path) is None
    (tmp_path / sel.SELECTION_FILE).write_text('{"step": 5}')
    with pytest.raises(DataError, match=r"selection\.json.*not a checkpoint selection"):
        sel.read_selection(tmp_path)
    (tmp_path / sel.SELECTION_FILE).write_text("{")
    with pytest.raises(DataError, match="not valid JSON"):
        sel.read_selection(tmp_path)


def test_kept_checkpoints_lists_complete_step_checkpoints_in_order(tmp_path: Path) -> None:
    for name in (step_checkpoint(1000), step_checkpoint(500), "step_12", "last", "step_abc"):
        (tmp_path / "checkpoints" / name).mkdir(parents=True)
        (tmp_path / "checkpoints" / name / "checkpoint.json").write_text("{}")
    (tmp_path / "checkpoints" / step_checkpoint(1500)).mkdir()  # unfinished: no checkpoint.json
    kept = kept_checkpoints(tmp_path)
    assert list(kept) == [500, 1000]
    assert kept[500] == tmp_path / "checkpoints" / "step_000500"
