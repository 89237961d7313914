"""Experiment presets: validation, the ablation, and the training configs each method and stage resolves to."""

from __future__ import annotations

from dataclasses import replace

import pytest

from human2locoman.errors import ConfigError
from human2locoman.experiment.paper import PAPER_TASKS, paper_task
from human2locoman.experiment.plan import (
    ABLATION_METHODS,
    MAIN_METHODS,
    PLANS,
    ExperimentPlan,
    Method,
    get_plan,
)
from human2locoman.experiment.run import training_preset
from human2locoman.training.config import train_config


def test_presets_are_valid_and_grow_from_smoke_to_full() -> None:
    sizes = [PLANS[name].robot_sets[-1] for name in ("smoke", "quick", "full")]
    assert sizes == sorted(sizes) and sizes[0] < sizes[1]
    # the paper's TC-Uni smaller and larger sets: demonstrations are cheap, training steps are what quick cuts
    assert PLANS["full"].robot_sets == PLANS["quick"].robot_sets == (20, 40)
    assert PLANS["quick"].train_steps < 60_000 and PLANS["quick"].lr_scale > 1
    assert PLANS["full"].rollouts == 24 and PLANS["full"].ood_rollouts == 12


@pytest.mark.parametrize(
    "change",
    [
        {"human_episodes": 1},
        {"robot_sets": ()},
        {"robot_sets": (4, 2)},
        {"robot_sets": (2, 2)},
        {"training": "huge"},
        {"methods": (Method("hit", pretrained=True),)},
        {"methods": (Method("mxt"), Method("mxt"))},
        {"train_steps": 0},
        {"rollouts": 0, "ood_rollouts": 0},
        {"workers": 0},
        {"paper_human_fraction": 0.0},
        {"paper_human_fraction": 1.5},
        {"bimanual_steps_scale": 0},
        {"task_action_noise": (("scooping", 0.2),)},
        {"task_action_noise": (("scoping", 0.005),)},
    ],
)
def test_plan_rejects_bad_settings(change: dict) -> None:
    with pytest.raises(ConfigError, match="experiment plan smoke"):
        replace(PLANS["smoke"], **change)


def test_ablation_adds_hpt_and_mxt_agg_once() -> None:
    plan = get_plan("quick", ablation=True)
    assert plan.methods == MAIN_METHODS + ABLATION_METHODS
    assert plan.with_ablation().methods == plan.methods
    assert [m.label for m in ABLATION_METHODS] == ["HPT-Scratch", "HPT-Pretrained", "MXT-Agg-Scratch",
                                                   "MXT-Agg-Pretrained"]  # fmt: skip


@pytest.mark.parametrize(("task", "mode"), [(t.task, t.mode) for t in PAPER_TASKS] + [("shoe_rack", "unimanual-left")])
def test_quick_and_full_take_each_tasks_robot_sets_and_scaled_human_data_from_the_paper(task: str, mode: str) -> None:
    paper = paper_task(task, mode)
    assert paper is not None and paper.task == task
    quick, full = get_plan("quick", task=task, mode=mode), get_plan("full", task=task, mode=mode, ablation=True)
    assert quick.robot_sets == full.robot_sets == paper.robot_sets
    assert full.human_episodes == paper.human_episodes and quick.human_episodes == round(paper.human_episodes / 3)
    assert quick.max_steps / quick.fps == full.max_steps / full.fps == paper.rollout_s
    assert full.methods == MAIN_METHODS + ABLATION_METHODS
    # two arms train twice as long in the quick plan; the full plan keeps the paper's steps
    scale = 2 if mode == "bimanual" else 1
    assert quick.train_steps == scale * PLANS["quick"].train_steps and quick.pretrain_steps is None
    assert full.train_steps == PLANS["full"].train_steps
    # the DART noise is smaller where the operator keeps too few demonstrations under 1 cm (scooping 2 of 74 seeds)
    assert quick.robot_action_noise == (0.005 if task in ("scooping", "pouring") else 0.01)
    # the fixed-size presets keep their own sizes for every task
    for name in ("smoke", "demo", "demo-smoke"):
        assert get_plan(name, task=task, mode=mode) == PLANS[name]


def test_a_pair_the_paper_did_not_run_keeps_the_presets_sizes() -> None:
    as_run = replace(PLANS["quick"], bimanual_steps_scale=1, task_action_noise=())
    assert get_plan("quick", task="pouring", mode="unimanual-right") == as_run
    assert len(PAPER_TASKS) == 6 and get_plan("quick", task="toy_collection", mode="unimanual-right") == as_run


@pytest.mark.parametrize(("task", "mode"), [(t.task, t.mode) for t in PAPER_TASKS] + [("pouring", "unimanual-right")])
def test_a_sized_plan_reads_as_run_and_sizing_it_again_changes_nothing(task: str, mode: str) -> None:
    sized = get_plan("quick", task=task, mode=mode)
    # plan.json must not show a scale that its train_steps already include
    assert sized.to_dict()["bimanual_steps_scale"] == 1 and sized.to_dict()["task_action_noise"] == {}
    assert sized.for_task(task, mode) == sized


def test_unknown_preset_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="--preset"):
        get_plan("medium")


def test_needs_human_only_with_a_pretrained_method() -> None:
    plan = ExperimentPlan("x", human_episodes=2, robot_sets=(2,), training="smoke", methods=(Method("hit"),))
    assert not plan.needs_human
    assert replace(plan, methods=(Method("hpt", pretrained=True),)).needs_human


@pytest.mark.parametrize("training", ["smoke", "quick", "full"])
@pytest.mark.parametrize("model", ["mxt", "hit", "hpt", "mxt_agg"])
def test_training_preset_of_every_model_stage_and_family(model: str, training: str) -> None:
    stages = ["scratch"] if model == "hit" else ["pretrain", "finetune", "scratch"]
    for stage in stages:
        config = train_config(training_preset(model, stage, "toy_collection", "unimanual-right", training))
        assert config.model.name == model
        assert config.embodiments == (["human"] if stage == "pretrain" else ["locoman"])
        assert config.optimizer.lr == pytest.approx({"pretrain": 1e-4}.get(stage, 2e-5 if model == "hit" else 5e-5))
        if training == "quick":
            assert config.data.image_sizes["main"] == (60, 160)
        if training == "full":
            assert config.data.chunk_size == 60  # the paper's TC-Uni chunk


def test_quick_runs_scale_every_learning_rate_and_apply_the_plan_overrides(tmp_path) -> None:
    from human2locoman.experiment.run import Experiment, run_config

    plan = get_plan("quick")
    experiment = Experiment(plan, "toy_collection", "unimanual-right", tmp_path / "exp")
    for model, stage in (("mxt", "pretrain"), ("mxt", "scratch"), ("hit", "scratch")):
        preset = train_config(training_preset(model, stage, "toy_collection", "unimanual-right", "quick"))
        config = run_config(experiment, model, stage)
        assert config.optimizer.lr == pytest.approx(preset.optimizer.lr * plan.lr_scale)
        assert config.steps == plan.train_steps and config.model.config.backbone == "conv"
    unscaled = Experiment(get_plan("smoke"), "toy_collection", "unimanual-right", tmp_path / "smoke")
    assert run_config(unscaled, "mxt", "scratch").optimizer.lr == pytest.approx(5e-5)
