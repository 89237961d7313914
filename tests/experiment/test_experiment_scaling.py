"""The data scaling (the paper's human-data figure): pretrained methods again on shares of the human set."""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

import pytest

from human2locoman.errors import ConfigError
from human2locoman.experiment.layout import read_stage_log
from human2locoman.experiment.plan import ABLATION_METHODS, MAIN_METHODS, Method, get_plan
from human2locoman.experiment.report import planned_runs
from human2locoman.experiment.run import Experiment, run_experiment

TASK, MODE = "toy_collection", "unimanual-right"
SCALED = replace(
    get_plan("smoke"), methods=(Method("mxt"), Method("mxt", pretrained=True)), robot_sets=(2,), human_episodes=4,
    human_shares=(0.5,), videos=0, select_rollouts=0,
)  # fmt: skip
"""A smoke experiment of MXT from scratch and pretrained, and pretrained on half of its 4 human demonstrations."""


def test_a_method_key_names_its_share_and_reads_back() -> None:
    shared = Method("mxt_agg", pretrained=True, human_share=0.25)
    assert (shared.key, shared.label) == ("mxt_agg-pretrained-h25", "MXT-Agg-Pretrained (25 % human)")
    for method in (*MAIN_METHODS, *ABLATION_METHODS, shared):
        assert Method.from_key(method.key) == method
    with pytest.raises(ConfigError, match="human_share"):
        Method("mxt", human_share=0.5)  # from scratch sees no human data


@pytest.mark.parametrize("shares", [(0.5, 0.25), (0.5, 0.5), (0.0,), (1.0,)])
def test_the_plan_rejects_shares_out_of_order_or_range(shares: tuple[float, ...]) -> None:
    with pytest.raises(ConfigError, match="human_shares"):
        replace(get_plan("smoke"), human_shares=shares)


def test_shares_add_one_pretraining_and_one_run_per_pretrained_method_on_the_largest_set(tmp_path: Path) -> None:
    plan = replace(get_plan("quick", ablation=True), human_shares=(0.25, 0.5))
    experiment = Experiment(plan, TASK, MODE, tmp_path)
    extra = plan.runs[len(plan.robot_sets) * len(plan.methods) :]
    assert [(m.key, n) for m, n in extra] == [(f"{k}-pretrained-h{p}", 40) for k in ("mxt", "hpt", "mxt_agg")
                                              for p in (25, 50)]  # fmt: skip
    assert [(m.key, n) for m, n in plan.runs] == planned_runs(json.loads(json.dumps(plan.to_dict())))
    models = ("hpt", "mxt", "mxt_agg")
    assert experiment.pretraining == [(model, share) for model in models for share in (1.0, 0.25, 0.5)]
    assert experiment.human_episodes(0.25) == 25 and experiment.human_dir(0.25).name == "human-25"


@pytest.fixture(scope="module")
def scaled(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("scaling")
    run_experiment(Experiment(SCALED, TASK, MODE, out, progress=False))
    return out


def test_a_share_pretrains_on_the_first_episodes_of_the_human_set(scaled: Path) -> None:
    whole = sorted((scaled / "data" / "human").glob("episode_*.hdf5"))
    half = sorted((scaled / "data" / "human-50").glob("episode_*.hdf5"))
    assert len(whole) == 4 and [p.name for p in half] == [p.name for p in whole[:2]]
    assert all(os.path.samefile(a, b) for a, b in zip(half, whole, strict=False))  # links, not copies
    trained = json.loads((scaled / "runs" / "mxt-pretrain-h50" / "result.json").read_text())
    assert trained["data"] == str(scaled / "data" / "human-50")
    stages = [e["stage"] for e in read_stage_log(scaled)]
    assert "collect/human-shares" in stages and "train/mxt-pretrain-h50" in stages
    assert "train/mxt-pretrained-h50-2" in stages


def test_the_report_plots_success_against_the_human_share(scaled: Path) -> None:
    report = (scaled / "report.md").read_text()
    section = report.split("## Human data")[1]
    rows = [line.split("|")[2:4] for line in section.splitlines() if line.startswith("| MXT-Pretrained |")]
    assert [(share.strip(), count.strip()) for share, count in rows] == [("0 %", "0"), ("50 %", "2"), ("100 %", "4")]
    assert (scaled / "human_scaling.png").stat().st_size > 1000 and "human_scaling.png" in report
    assert "| MXT-Pretrained (50 % human) | 2 |" in report.split("## Plots")[0]  # its row in the main table


def test_adding_shares_to_a_finished_experiment_asks_for_overwrite(scaled: Path) -> None:
    before = {p: p.stat().st_mtime_ns for p in scaled.rglob("*") if p.is_file()}
    more = Experiment(replace(SCALED, human_shares=(0.25, 0.5)), TASK, MODE, scaled, progress=False)
    with pytest.raises(ConfigError, match=r"plan\.human_shares"):
        run_experiment(more)
    assert {p: p.stat().st_mtime_ns for p in scaled.rglob("*") if p.is_file()} == before
