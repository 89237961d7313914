"""Closed-loop evaluation of a smoke-trained MXT: reproducible per seed, parallel == serial, report files,
validation loss with the checkpoint's statistics, and one-line CLI errors."""

from __future__ import annotations

import argparse
import copy
import json
from pathlib import Path
from typing import Any

import imageio.v2 as imageio
import numpy as np
import pytest
import torch
import yaml

from human2locoman.data.synthetic import write_dataset
from human2locoman.errors import ConfigError, DataError
from human2locoman.evaluation.cli import register
from human2locoman.evaluation.evaluate import (
    EvalConfig,
    EvalResult,
    evaluate,
    film_first_success,
    plan_jobs,
    validation_loss,
)
from human2locoman.evaluation.report import write_report
from human2locoman.evaluation.rollout import RolloutConfig, RolloutRecord
from human2locoman.training.presets import load_preset
from human2locoman.training.trainer import Trainer

NAME = "locoman_unimanual_right"
MODE = "unimanual-right"
STEPS = 12


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A smoke-trained checkpoint, its training data and a held-out directory of the same embodiment."""
    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("eval")
    write_dataset(root / "robot", NAME, 3, 12, image_size=(32, 64), seed=0)
    write_dataset(root / "val", NAME, 1, 10, image_size=(32, 64), seed=7)
    write_dataset(root / "human", "human_unimanual_right", 1, 6, image_size=(32, 64), seed=1)
    config = load_preset("mxt-scratch-smoke", ["steps=3", "eval_every=3", "checkpoint_every=3"])
    Trainer(config, [root / "robot"], root / "run", progress=False).fit()
    return {"checkpoint": root / "run" / "checkpoints" / "last", "val": root / "val", "human": root / "human",
            "root": root}  # fmt: skip


def run(trained: dict[str, Path], out: str, workers: int, rerun: bool = False) -> EvalResult:
    config = EvalConfig(
        checkpoints={"smoke": trained["checkpoint"]},
        out=trained["root"] / out,
        rollout=RolloutConfig(mode=MODE, max_steps=STEPS, replan_every=4),
        rollouts=1,
        ood_rollouts=1,
        workers=workers,
        seed=11,
        videos=1,
        rerun=rerun,
        val_data=trained["val"],
        progress=False,
    )
    return evaluate(config)


def without_timing(result: EvalResult) -> dict[str, Any]:
    data = copy.deepcopy(result.to_dict())
    data.pop("timing")
    for checkpoint in data["checkpoints"]:
        for rollout in checkpoint["rollouts"]:
            rollout.pop("seconds")
    return data


@pytest.fixture(scope="module")
def serial(trained: dict[str, Path]) -> EvalResult:
    return run(trained, "serial", workers=1)


def test_same_seed_gives_the_same_result_in_one_process_or_a_pool(trained: dict[str, Path], serial: EvalResult) -> None:
    again = run(trained, "again", workers=1)
    pooled = run(trained, "pooled", workers=2)
    assert without_timing(again) == without_timing(serial)
    assert without_timing(pooled) == without_timing(serial)
    rollouts = serial.checkpoints[0].records
    assert [r.split for r in rollouts] == ["id", "ood"]
    assert all(r.steps == STEPS for r in rollouts)  # the untrained-for-the-task policy never finishes early
    assert (trained["root"] / "pooled" / "videos" / rollouts[0].video).is_file()


def test_report_files(trained: dict[str, Path], serial: EvalResult) -> None:
    out = trained["root"] / "serial"
    paths = write_report(serial, out)
    data = json.loads(paths["json"].read_text())
    checkpoint = data["checkpoints"][0]
    assert checkpoint["label"] == "smoke" and checkpoint["model"] == "mxt" and checkpoint["step"] == 3
    assert set(checkpoint["metrics"]) == {"id", "ood"}
    assert checkpoint["metrics"]["id"]["seeds"] == [serial.checkpoints[0].records[0].seed]
    assert np.isfinite(checkpoint["val_loss"]) and checkpoint["val_loss"] > 0
    markdown = paths["markdown"].read_text()
    assert "| checkpoint | model | step | ID SR | ID TS | OOD SR | OOD TS | val loss |" in markdown
    row = next(line for line in markdown.splitlines() if line.startswith("| smoke | mxt | 3 |"))
    assert f"{checkpoint['val_loss']:.4f}" in row
    assert paths["plot"].stat().st_size > 0
    video = out / "videos" / serial.checkpoints[0].records[0].video
    frames = imageio.mimread(str(video))
    assert len(frames) == STEPS and frames[0].ndim == 3


def test_filmed_rollouts_also_as_rerun_recordings(trained: dict[str, Path]) -> None:
    from rerun.chunk import RrdReader

    result = run(trained, "rerun", workers=1, rerun=True)
    videos = trained["root"] / "rerun" / "videos"
    rrd = (videos / result.checkpoints[0].records[0].video).with_suffix(".rrd")
    summary = RrdReader(rrd).store().summary()
    for entity in ("/images/third_person", "/action/eef", "/proprio/eef", "/world/body", "/task/substeps", "/info"):
        assert f"{entity} rows=" in summary, entity
    assert f"/action/gripper rows={STEPS} " in summary
    assert [p.suffix for p in sorted(videos.iterdir())] == [".mp4", ".rrd"]  # the filmed (in-distribution) one only


def test_validation_loss_uses_the_checkpoints_statistics(trained: dict[str, Path]) -> None:
    own = validation_loss(trained["checkpoint"], trained["val"], MODE)
    on_training_data = validation_loss(trained["checkpoint"], trained["root"] / "robot", MODE)
    assert np.isfinite(own) and np.isfinite(on_training_data) and own != on_training_data
    with pytest.raises(DataError, match="no episodes of"):
        validation_loss(trained["checkpoint"], trained["human"], MODE)


def h2l_eval(*argv: str) -> int:
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["eval", *argv])
    return int(args.func(args))


def test_h2l_eval_writes_the_report(trained: dict[str, Path]) -> None:
    out = trained["root"] / "cli"
    code = h2l_eval("--checkpoint", f"smoke={trained['checkpoint']}", "--task", "toy_collection", "--mode", MODE,
                    "--rollouts", "1", "--ood-rollouts", "0", "--max-steps", "4", "--out", str(out),
                    "--no-progress")  # fmt: skip
    assert code == 0
    data = json.loads((out / "eval.json").read_text())
    assert data["checkpoints"][0]["metrics"]["id"]["rollouts"] == 1
    assert data["checkpoints"][0]["metrics"]["ood"]["rollouts"] == 0
    assert data["settings"]["stop_on_loss"] is True
    assert (out / "summary.md").is_file()
    lost = trained["root"] / "cli-lost"
    code = h2l_eval("--checkpoint", f"smoke={trained['checkpoint']}", "--rollouts", "1", "--ood-rollouts", "0",
                    "--max-steps", "4", "--run-lost", "--out", str(lost), "--no-progress")  # fmt: skip
    assert code == 0 and json.loads((lost / "eval.json").read_text())["settings"]["stop_on_loss"] is False


@pytest.mark.parametrize(
    ("argv", "error", "message"),
    [
        (["--checkpoint", "{missing}"], DataError, "checkpoint directory not found"),
        (["--checkpoint", "{checkpoint}", "--task", "laundry"], ConfigError, "unknown task 'laundry'"),
        (["--checkpoint", "{checkpoint}", "--mode", "bimanual"], ConfigError, "not locoman_bimanual"),
        (["--checkpoint", "{checkpoint}", "--workers", "0"], ConfigError, "--workers"),
    ],
)
def test_h2l_eval_user_errors_are_one_line(
    trained: dict[str, Path], tmp_path: Path, argv: list[str], error: type[Exception], message: str
) -> None:
    values = {"missing": str(tmp_path / "missing"), "checkpoint": str(trained["checkpoint"])}
    with pytest.raises(error, match=message) as caught:
        h2l_eval(*[a.format(**values) for a in argv], "--out", str(tmp_path / "out"))
    assert "\n" not in str(caught.value)


def test_a_task_config_without_the_ood_objects_fails_before_any_rollout(
    trained: dict[str, Path], tmp_path: Path
) -> None:
    from human2locoman.tasks.registry import load_config

    config = load_config("toy_collection")
    del config["sets"]["ood"]
    path = tmp_path / "toys.yaml"
    path.write_text(yaml.safe_dump(config))
    with pytest.raises(ConfigError, match="unknown object set 'ood'"):
        h2l_eval("--checkpoint", str(trained["checkpoint"]), "--task-config", str(path), "--out", str(tmp_path / "o"))
    assert not (tmp_path / "o").exists()


def test_a_success_is_filmed_where_the_filmed_rollouts_all_failed(tmp_path: Path) -> None:
    checkpoints = {name: tmp_path / name for name in "abc"}
    config = EvalConfig(checkpoints, tmp_path / "eval", rollouts=3, ood_rollouts=1, videos=1)
    jobs = plan_jobs(config)
    outcomes = {"a": [False, True, True, True], "b": [True, True, False, False], "c": [False, False, False, True]}
    records = [
        RolloutRecord(job.label, job.split, job.index, job.seed, ("grasp",), (3 if won else None,), 9, "",
                      job.video.name if job.video else None)
        for job in jobs
        for won in [outcomes[job.label][job.index + (3 if job.split == "ood" else 0)]]
    ]  # fmt: skip
    asked = []

    def run(again: list, rollout: RolloutConfig) -> list[RolloutRecord]:
        asked.extend(again)
        return [RolloutRecord(j.label, j.split, j.index, j.seed, ("grasp",), (3,), 9, "", j.video.name) for j in again]

    filmed = film_first_success(config, jobs, records, run)
    assert [(j.label, j.split, j.index) for j in asked] == [("a", "id", 1)]
    assert asked[0].video == tmp_path / "eval" / "videos" / "a_id_1.mp4" and asked[0].seed == jobs[1].seed
    assert filmed[1].video == "a_id_1.mp4" and filmed[1].success
    assert [r for i, r in enumerate(filmed) if i != 1] == [r for i, r in enumerate(records) if i != 1]
    assert film_first_success(EvalConfig(config.checkpoints, config.out, videos=0), jobs, records, run) == records
    assert len(asked) == 1


def test_a_lost_episode_ends_the_rollout_there(trained: dict[str, Path], monkeypatch: pytest.MonkeyPatch) -> None:
    from human2locoman.tasks.toy_collection import ToyCollection

    calls = {"n": 0}

    def lost_after_three(self: ToyCollection, env: Any, plan: Any) -> str | None:
        calls["n"] += 1
        return "the toy fell" if calls["n"] >= 3 else None

    monkeypatch.setattr(ToyCollection, "lost", lost_after_three)
    records = {}
    for stop in (True, False):
        calls["n"] = 0
        rollout = RolloutConfig(mode=MODE, max_steps=STEPS, replan_every=4, stop_on_loss=stop)
        config = EvalConfig({"smoke": trained["checkpoint"]}, trained["root"] / f"lost-{stop}", rollout, 1, 0,
                            seed=11, progress=False)  # fmt: skip
        records[stop] = evaluate(config).checkpoints[0].records[0]
    assert records[True].steps == 3 and records[True].explanation.endswith("; ended early: the toy fell")
    assert records[False].steps == STEPS and "ended early" not in records[False].explanation
    assert not records[True].success and calls["n"] == 0
