"""The smoke experiment end to end (data, training, evaluation, report), its resumability and its CLI."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from human2locoman.errors import ConfigError
from human2locoman.evaluation.selection import read_selection
from human2locoman.experiment.cli import register
from human2locoman.experiment.layout import read_stage_log
from human2locoman.experiment.plan import get_plan
from human2locoman.experiment.report import verdict
from human2locoman.experiment.run import Experiment, final_checkpoint, run_experiment
from human2locoman.training.trainer import step_checkpoint

TASK, MODE = "toy_collection", "unimanual-right"


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("experiment")
    run_experiment(Experiment(get_plan("smoke"), TASK, MODE, out, progress=False))
    return out


def test_smoke_experiment_writes_table_plots_and_videos(finished: Path) -> None:
    plan = get_plan("smoke")
    report = (finished / "report.md").read_text()
    labels = [json.loads((finished / "eval" / "eval.json").read_text())["checkpoints"][i]["label"] for i in range(6)]
    assert labels == [f"{m.key}-{n}" for n in plan.robot_sets for m in plan.methods]
    table = report.split("## Plots")[0]
    rows = [line for line in table.splitlines() if line.startswith("| ") and line.split("|")[2].strip().isdigit()]
    assert [(r.split("|")[1].strip(), int(r.split("|")[2])) for r in rows] == [
        (m.label, n) for n in plan.robot_sets for m in plan.methods
    ]
    assert all(r.count("/") >= 4 for r in rows)  # SR and TS, in- and out-of-distribution
    for plot in ("validation_loss.png", "best_validation_loss.png", "eval/substeps.png"):
        assert (finished / plot).stat().st_size > 1000
        assert plot in report
    timed = report.split("## Wall time per stage")[1]
    assert "| collect/human |" in timed and "| evaluate |" in timed and "| total |" in timed
    videos = sorted((finished / "eval" / "videos").glob("*.mp4"))
    assert len(videos) == len(labels) and all(str(v.relative_to(finished)) in report for v in videos)
    for n in plan.robot_sets:
        assert len(list((finished / "data" / f"robot-{n}").glob("episode_*.hdf5"))) == n


def test_robot_runs_are_evaluated_at_the_checkpoint_chosen_by_rollouts(finished: Path) -> None:
    plan = get_plan("smoke")
    evaluated = {c["label"]: c for c in json.loads((finished / "eval" / "eval.json").read_text())["checkpoints"]}
    for method in plan.methods:
        for n in plan.robot_sets:
            run = finished / "runs" / f"{method.key}-{n}"
            selection = read_selection(run)
            assert selection is not None and selection.rollouts == plan.select_rollouts
            assert selection.step in selection.successes
            assert final_checkpoint(run) == run / "checkpoints" / step_checkpoint(selection.step)
            assert Path(evaluated[f"{method.key}-{n}"]["path"]) == final_checkpoint(run)
    pretrain = finished / "runs" / "mxt-pretrain"
    assert read_selection(pretrain) is None and final_checkpoint(pretrain) == pretrain / "checkpoints" / "last"
    report = (finished / "report.md").read_text()
    assert "## Learning curve and checkpoint choice" in report and "| MXT-Pretrained | 3 | 2: " in report
    assert (finished / "learning_curve.png").stat().st_size > 1000


def test_second_run_skips_every_finished_stage(finished: Path) -> None:
    checkpoint = finished / "runs" / "mxt-pretrained-3" / "checkpoints" / "best"
    before = {p: p.stat().st_mtime_ns for p in checkpoint.iterdir()}
    first = read_stage_log(finished)
    run_experiment(Experiment(get_plan("smoke"), TASK, MODE, finished, progress=False))
    second = read_stage_log(finished)[len(first) :]
    assert [e["stage"] for e in second] == [e["stage"] for e in first]
    assert {e["status"] for e in first} == {"ran"}
    assert [e["status"] for e in second] == ["skipped"] * (len(second) - 1) + ["ran"]  # the report is rewritten
    assert {p: p.stat().st_mtime_ns for p in checkpoint.iterdir()} == before


def test_cli_resumes_and_refuses_another_seed(finished: Path) -> None:
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest="command"))
    common = ["experiment", "--task", TASK, "--mode", MODE, "--preset", "smoke", "--out", str(finished)]
    args = parser.parse_args([*common, "--no-progress"])
    assert args.func(args) == 0
    assert read_stage_log(finished)[-2]["status"] == "skipped"
    args = parser.parse_args([*common, "--seed", "1"])
    with pytest.raises(ConfigError, match="seed"):
        args.func(args)


def test_a_run_without_its_result_is_retrained_and_evaluation_redone(finished: Path) -> None:
    (finished / "runs" / "hit-2" / "result.json").unlink()
    first = len(read_stage_log(finished))
    run_experiment(Experiment(get_plan("smoke"), TASK, MODE, finished, progress=False))
    ran = [e["stage"] for e in read_stage_log(finished)[first:] if e["status"] == "ran"]
    assert ran == ["train/hit-2", "evaluate", "report"]


def test_verdict_compares_pretrained_with_scratch_overall_and_ood() -> None:
    def row(key: str, ids: int, oods: int) -> dict:
        split = {"rollouts": 4, "task_score": 0, "max_task_score": 12}
        metrics = {"id": {**split, "successes": ids, "success_rate": ids / 4},
                   "ood": {**split, "successes": oods, "success_rate": oods / 4}}  # fmt: skip
        return {"key": key, "size": 20, "metrics": metrics}

    lines = verdict([row("mxt-pretrained", 3, 1), row("mxt-scratch", 1, 2)], "mxt-pretrained", "mxt-scratch")
    assert lines == [
        "- 20 robot trajectories: SR overall 50% vs 38% (pretraining higher), OOD 25% vs 50% (scratch higher)."
    ]
    with_losses = [
        {**row("mxt-pretrained", 0, 0), "best_val_loss": 0.25},
        {**row("mxt-scratch", 0, 0), "best_val_loss": 0.5},
    ]
    assert verdict(with_losses, "mxt-pretrained", "mxt-scratch") == [
        "- 20 robot trajectories: SR overall 0% vs 0% (equal), OOD 0% vs 0% (equal); "
        "best robot validation loss 0.2500 vs 0.5000 (pretraining lower)."
    ]


def fake_evaluated(out: Path, experiment: Experiment) -> None:
    """``out`` as an experiment of ``experiment``'s plan left it: its plan, results and evaluation."""
    plan = experiment.plan
    (out / "eval").mkdir(parents=True)
    (out / "plan.json").write_text(json.dumps(experiment.to_dict()))
    labels = [experiment.label(m, n) for n in plan.robot_sets for m in plan.methods]
    for method, size in [(m, n) for n in plan.robot_sets for m in plan.methods]:
        experiment.run_dir(method, size).mkdir(parents=True)
        (experiment.run_dir(method, size) / "result.json").write_text("{}")
    settings = {"rollouts": plan.rollouts, "ood_rollouts": plan.ood_rollouts, "fps": plan.fps,
                "max_steps": plan.max_steps, "replan_every": plan.replan_every}  # fmt: skip
    eval_json = {"seed": experiment.seed, "settings": settings, "checkpoints": [{"label": label} for label in labels]}
    (out / "eval" / "eval.json").write_text(json.dumps(eval_json))


def test_another_plan_does_not_replace_a_finished_evaluation_without_overwrite(tmp_path: Path) -> None:
    fake_evaluated(tmp_path, Experiment(get_plan("smoke"), TASK, MODE, tmp_path))
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    with pytest.raises(ConfigError, match="holds the results of an earlier run") as caught:
        run_experiment(Experiment(get_plan("smoke", ablation=True), TASK, MODE, tmp_path, progress=False))
    message = str(caught.value)
    assert "plan.methods" in message and "--overwrite" in message and "\n" not in message
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before


def test_an_evaluation_with_other_rollout_settings_is_not_counted_as_done(tmp_path: Path) -> None:
    from dataclasses import replace

    from human2locoman.experiment.run import evaluated

    experiment = Experiment(get_plan("smoke"), TASK, MODE, tmp_path)
    fake_evaluated(tmp_path, experiment)
    assert evaluated(experiment)
    more = Experiment(replace(experiment.plan, rollouts=experiment.plan.rollouts + 1), TASK, MODE, tmp_path)
    assert not evaluated(more)


def test_a_plan_file_from_before_the_selection_margin_reads_as_margin_0(tmp_path: Path) -> None:
    from dataclasses import replace

    from human2locoman.experiment.run import _check_plan

    experiment = Experiment(get_plan("smoke"), TASK, MODE, tmp_path)
    older = experiment.to_dict()
    del older["plan"]["select_margin"], older["plan"]["human_shares"]
    (tmp_path / "plan.json").write_text(json.dumps(older))
    _check_plan(experiment)
    with pytest.raises(ConfigError, match=r"other plan\.select_margin; use another --out"):
        _check_plan(Experiment(replace(experiment.plan, select_margin=1), TASK, MODE, tmp_path))
