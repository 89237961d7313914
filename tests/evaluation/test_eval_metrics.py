"""Metrics on hand-built rollout records, rollout seeds, checkpoint labels and config checks (no simulation)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from human2locoman.errors import ConfigError
from human2locoman.evaluation.evaluate import EvalConfig, label_checkpoints, plan_jobs
from human2locoman.evaluation.metrics import summarize
from human2locoman.evaluation.rollout import RolloutConfig, RolloutJob, RolloutRecord, rollout_seeds
from human2locoman.tasks.base import SubstepMonitor

SUBSTEPS = ("grasp", "release")


def record(index: int, completed: tuple[int | None, ...], steps: int = 50, split: str = "id") -> RolloutRecord:
    return RolloutRecord("ckpt", split, index, 100 + index, SUBSTEPS, completed, steps, "hand-built")


def test_success_rate_task_score_and_substep_rates_are_exact() -> None:
    records = [
        record(0, (10, 30)),  # success: 2 substeps + 1 = 3 points
        record(1, (12, None)),  # grasp only: 1 point
        record(2, (None, None)),  # nothing: 0
        record(3, (5, 20)),  # success: 3
    ]
    metrics = summarize(records, SUBSTEPS)
    assert (metrics.rollouts, metrics.successes) == (4, 2)
    assert metrics.success_rate == 0.5
    assert (metrics.task_score, metrics.max_task_score) == (7, 12)
    assert metrics.mean_task_score == 7 / 4
    assert metrics.substep_counts == {"grasp": 3, "release": 2}
    assert metrics.substep_success == {"grasp": 0.75, "release": 0.5}
    assert metrics.seeds == (100, 101, 102, 103)
    as_dict = metrics.to_dict()
    assert as_dict["success_rate"] == 0.5 and as_dict["seeds"] == [100, 101, 102, 103]


def test_no_rollouts_give_zero_rates() -> None:
    metrics = summarize([], SUBSTEPS)
    assert (metrics.success_rate, metrics.mean_task_score, metrics.max_task_score) == (0.0, 0.0, 0)
    assert metrics.substep_success == {"grasp": 0.0, "release": 0.0}


def test_records_of_another_task_are_refused() -> None:
    other = RolloutRecord("ckpt", "id", 0, 1, ("push",), (3,), 10, "")
    with pytest.raises(ConfigError, match="substeps"):
        summarize([other], SUBSTEPS)


def test_record_from_a_task_result_keeps_when_each_substep_latched() -> None:
    monitor = SubstepMonitor(SUBSTEPS)
    conditions = [(False, False), (True, False), (False, True), (False, False), (True, True)]
    for grasp, release in conditions:
        monitor.update({"grasp": grasp, "release": release}, {"grasp": "far", "release": "outside"})
    result = monitor.result()
    job = RolloutJob("ckpt", Path("ckpt"), "ood", 4, 77, Path("out/videos/ckpt_ood_4.mp4"))
    rec = RolloutRecord.from_result(job, result, seconds=1.5)
    assert rec.completed_at == (1, 2)
    assert (rec.success, rec.score, rec.max_score) == (result.success, result.score, result.max_score)
    np.testing.assert_array_equal(rec.flags(), result.flags)
    assert rec.to_dict()["substeps"] == {"grasp": 1, "release": 2}
    assert rec.video == "ckpt_ood_4.mp4" and rec.steps == 5


def test_flags_of_an_unfinished_rollout() -> None:
    flags = record(0, (2, None), steps=4).flags()
    np.testing.assert_array_equal(flags, [[False, False], [False, False], [True, False], [True, False]])


def test_rollout_seeds_derive_from_the_base_seed_and_split() -> None:
    first = rollout_seeds(3, "id", 5)
    assert first == rollout_seeds(3, "id", 5)
    assert rollout_seeds(3, "id", 2) == first[:2]
    assert len(set(first)) == 5
    assert set(first).isdisjoint(rollout_seeds(3, "ood", 5))
    assert first != rollout_seeds(4, "id", 5)
    with pytest.raises(ConfigError, match="unknown split"):
        rollout_seeds(0, "test", 1)


def test_checkpoint_labels(tmp_path: Path) -> None:
    run = tmp_path / "mxt-scratch" / "checkpoints" / "last"
    labels = label_checkpoints([str(run), f"pre={tmp_path / 'a'}"])
    assert labels == {"mxt-scratch/last": run, "pre": tmp_path / "a"}
    with pytest.raises(ConfigError, match="labelled 'x'"):
        label_checkpoints([f"x={tmp_path / 'a'}", f"x={tmp_path / 'b'}"])


def test_jobs_share_seeds_across_checkpoints_and_film_the_first_in_distribution_rollouts(tmp_path: Path) -> None:
    config = EvalConfig({"a": tmp_path / "a", "b": tmp_path / "b"}, tmp_path / "out", rollouts=3, ood_rollouts=2,
                        seed=5, videos=2)  # fmt: skip
    jobs = plan_jobs(config)
    assert len(jobs) == 10
    seeds = {label: [j.seed for j in jobs if j.label == label] for label in ("a", "b")}
    assert seeds["a"] == seeds["b"] == rollout_seeds(5, "id", 3) + rollout_seeds(5, "ood", 2)
    filmed = [(j.label, j.split, j.index) for j in jobs if j.video is not None]
    assert filmed == [("a", "id", 0), ("a", "id", 1), ("b", "id", 0), ("b", "id", 1)]


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"checkpoints": {}}, "at least one checkpoint"),
        ({"rollouts": 0, "ood_rollouts": 0}, "not both 0"),
        ({"rollouts": -1}, "--rollouts"),
        ({"workers": 0}, "--workers"),
        ({"videos": -2}, "--videos"),
    ],
)
def test_eval_config_rejects_bad_options(tmp_path: Path, overrides: dict, message: str) -> None:
    options = {"checkpoints": {"a": tmp_path}, "out": tmp_path / "out", **overrides}
    with pytest.raises(ConfigError, match=message):
        EvalConfig(**options)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"task": "laundry"}, "unknown task 'laundry'"),
        ({"mode": "tripedal"}, "--mode"),
        ({"max_steps": 0}, "--max-steps"),
        ({"fps": 0.0}, "--fps"),
        ({"replan_every": 0}, "--replan"),
    ],
)
def test_rollout_config_rejects_bad_options(overrides: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        RolloutConfig(**overrides)
