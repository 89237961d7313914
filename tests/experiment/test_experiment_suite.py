"""``h2l experiment --all``: one experiment per paper task, sized from the paper, run in order, and the Table II
summary with the paper's figures beside ours."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from human2locoman.cli import main
from human2locoman.experiment import suite as suite_module
from human2locoman.experiment.paper import PAPER_TABLE_II, PAPER_TASKS, paper_cell
from human2locoman.experiment.run import Experiment
from human2locoman.experiment.suite import SUMMARY_FILE, run_suite, suite, write_summary


def test_the_suite_is_the_papers_six_tasks_each_sized_from_the_paper(tmp_path: Path) -> None:
    experiments = suite("quick", tmp_path, ablation=True, seed=3)
    assert [(e.task, e.mode) for e in experiments] == [(t.task, t.mode) for t in PAPER_TASKS]
    assert [e.out for e in experiments] == [tmp_path / t.short for t in PAPER_TASKS]
    for experiment, entry in zip(experiments, PAPER_TASKS, strict=True):
        assert experiment.plan.robot_sets == entry.robot_sets and experiment.seed == 3
        assert len(experiment.plan.methods) == 7  # HIT, MXT x2, and the ablation's HPT x2, MXT-Agg x2


def test_table_ii_holds_every_task_method_and_set_and_the_cells_find_their_sizes() -> None:
    shorts = {t.short for t in PAPER_TASKS}
    assert len(PAPER_TABLE_II) == 6 and all(set(row) == shorts for row in PAPER_TABLE_II.values())
    tc_bi = PAPER_TASKS[1]
    assert paper_cell("mxt-pretrained", 60, tc_bi).ood_sr == 100  # type: ignore[union-attr]
    assert paper_cell("hit", 30, tc_bi).id_ts == 37  # type: ignore[union-attr]
    assert paper_cell("hit", 40, tc_bi) is None and paper_cell("hpt-scratch", 30, tc_bi) is None


def _split(successes: int, rollouts: int, score: int) -> dict[str, int]:
    return {"successes": successes, "rollouts": rollouts, "task_score": score, "max_task_score": 3 * rollouts}


def fake_finished(experiment: Experiment, results: dict[str, tuple[int, int]]) -> None:
    """``experiment.out`` as a finished run leaves it for the report: ``label -> (ID, OOD successes)``."""
    out = experiment.out
    (out / "eval").mkdir(parents=True)
    (out / "plan.json").write_text(json.dumps(experiment.to_dict()))
    checkpoints = []
    for label, (id_successes, ood_successes) in results.items():
        (out / "runs" / label).mkdir(parents=True)
        (out / "runs" / label / "result.json").write_text(json.dumps({"best_val_loss": 0.3, "val_losses": {}}))
        metrics = {"id": _split(id_successes, 24, 2 * id_successes), "ood": _split(ood_successes, 12, ood_successes)}
        checkpoints.append({"label": label, "metrics": metrics})
    (out / "eval" / "eval.json").write_text(json.dumps({"checkpoints": checkpoints}))


def test_the_summary_puts_the_papers_figures_beside_ours_and_names_what_is_not_run(tmp_path: Path) -> None:
    [tc_uni, *_] = suite("quick", tmp_path)
    fake_finished(tc_uni, {"hit-20": (12, 3), "mxt-scratch-20": (18, 3), "mxt-pretrained-20": (12, 6),
                           "hit-40": (6, 0), "mxt-scratch-40": (12, 6), "mxt-pretrained-40": (18, 9)})  # fmt: skip
    summary = write_summary(tmp_path).read_text()
    assert summary == (tmp_path / SUMMARY_FILE).read_text()
    # ours 18/24 = 75 % against the paper's 70.8 % (MXT-Scratch, 20 trajectories): +4.2 points
    assert "| MXT-Scratch | 20 | 75.0 (18/24) | 70.8 | +4.2 | 36 | 56 | 25.0 (3/12) | 33.3 | -8.3 | 3 | 20 |" in summary
    assert "| MXT-Pretrained | 40 | 75.0 (18/24) | 95.8 | -20.8 |" in summary
    # 20: pretrained lower overall (18/36 vs 21/36) but higher OOD, the paper higher in both; 40: both agree
    assert "- 20 robot trajectories, pretraining vs scratch: overall lower, OOD higher (paper: overall higher, OOD " \
           "higher; differs)." in summary  # fmt: skip
    assert "- 40 robot trajectories, pretraining vs scratch: overall higher, OOD higher (paper: overall higher, OOD " \
           "higher; agrees)." in summary  # fmt: skip
    assert summary.count("Not evaluated yet") == 5


def test_run_suite_runs_each_task_in_order_then_writes_the_summary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    ran: list[str] = []
    monkeypatch.setattr(suite_module, "run_experiment", lambda experiment: ran.append(experiment.out.name))
    summary = run_suite(suite("smoke", tmp_path), tmp_path)
    assert ran == [t.short for t in PAPER_TASKS] and summary == tmp_path / SUMMARY_FILE
    assert summary.read_text().count("Not evaluated yet") == 6


def test_all_with_a_task_is_a_one_line_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["experiment", "--all", "--task", "pouring", "--out", str(tmp_path / "all")]) == 2
    error = capsys.readouterr().err.strip()
    assert "leave out --task and --mode" in error and "\n" not in error
    assert not (tmp_path / "all").exists()


def test_h2l_experiment_all_runs_the_suite_into_out(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    ran: list[tuple[str, tuple[int, ...]]] = []
    monkeypatch.setattr(suite_module, "run_experiment", lambda e: ran.append((e.out.name, e.plan.robot_sets)))
    assert main(["experiment", "--all", "--preset", "quick", "--out", str(tmp_path / "all"), "--no-progress"]) == 0
    assert ran == [(t.short, t.robot_sets) for t in PAPER_TASKS]
    assert (tmp_path / "all" / SUMMARY_FILE).exists()
