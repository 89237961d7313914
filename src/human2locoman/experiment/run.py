"""Run an experiment stage by stage into one folder; every stage is skipped when its outputs exist.

The folder's layout is ``experiment.layout``'s.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

from human2locoman import atomic
from human2locoman.errors import ConfigError, DataError
from human2locoman.experiment.layout import EVAL_DIR, PLAN_FILE, RESULT_FILE, STAGE_LOG
from human2locoman.experiment.plan import ExperimentPlan, Method, check_mode, share_episodes, share_percent
from human2locoman.outdir import results_error

if TYPE_CHECKING:
    from human2locoman.evaluation.rollout import RolloutConfig
    from human2locoman.training.config import TrainConfig

LOG = logging.getLogger(__name__)
ROBOT_SEED_OFFSET = 100_000
"""Robot demonstrations use seeds from ``seed + ROBOT_SEED_OFFSET``, apart from the human ones."""
DATA_KEYS = (
    "human_episodes", "robot_sets", "training", "train_steps", "fps", "full_resolution", "lr_scale", "train_overrides",
    "pretrain_steps", "robot_action_noise", "select_rollouts", "select_margin",
)  # fmt: skip
EVAL_KEYS = ("methods", "human_shares", "rollouts", "ood_rollouts", "max_steps", "replan_every")
"""Plan keys besides ``DATA_KEYS`` that the evaluation depends on: a finished evaluation of other values is only
replaced with ``overwrite``."""
TASK_PRESETS = {"shoe_rack": {"bimanual": "shoe_rack_bimanual"}}
"""Task -> mode -> the name of its paper training preset, where it is not the task's own name."""


@dataclass(frozen=True)
class Experiment:
    """One experiment: ``plan`` on ``task`` in ``mode`` into ``out``, seeded by ``seed``; ``overwrite`` lets it
    redo a finished evaluation of another plan there; ``rerun`` saves each filmed rollout as a Rerun ``.rrd``."""

    plan: ExperimentPlan
    task: str
    mode: str
    out: Path
    seed: int = 0
    progress: bool = True
    overwrite: bool = False
    rerun: bool = False

    def __post_init__(self) -> None:
        check_mode(self.mode)
        if self.seed < 0:
            raise ConfigError(f"--seed must be >= 0, got {self.seed}")

    def human_dir(self, share: float = 1.0) -> Path:
        """The human set, or (``share`` below 1) the hard links to its first :meth:`human_episodes` of it."""
        return self.out / "data" / ("human" if share == 1.0 else f"human-{share_percent(share)}")

    def human_episodes(self, share: float = 1.0) -> int:
        return share_episodes(share, self.plan.human_episodes)

    def robot_dir(self, size: int | None = None) -> Path:
        return self.out / "data" / ("robot" if size is None else f"robot-{size}")

    def pretrain_dir(self, model: str, share: float = 1.0) -> Path:
        suffix = "" if share == 1.0 else f"-h{share_percent(share)}"
        return self.out / "runs" / f"{model}-pretrain{suffix}"

    @property
    def pretraining(self) -> list[tuple[str, float]]:
        """``(model, human share)`` of every pretraining run, in order."""
        methods = [m for m, _ in self.plan.runs if m.pretrained]
        return list(dict.fromkeys((m.model, m.human_share) for m in sorted(methods, key=lambda m: m.model)))

    def run_dir(self, method: Method, size: int) -> Path:
        return self.out / "runs" / f"{method.key}-{size}"

    def label(self, method: Method, size: int) -> str:
        return f"{method.key}-{size}"

    def to_dict(self) -> dict[str, Any]:
        return {"task": self.task, "mode": self.mode, "seed": self.seed, "plan": self.plan.to_dict()}


class StageLog:
    """Numbered stages: logs each title, skips the finished ones, adds the outcome to ``stages.jsonl`` (atomically)."""

    def __init__(self, out: Path, total: int) -> None:
        self.path, self.total, self.index = out / STAGE_LOG, total, 0

    def run(self, name: str, title: str, done: bool, action: Callable[[], object]) -> None:
        """Run ``action()`` unless ``done``; either way log it as stage ``name``."""
        self.index += 1
        status = "skipped" if done else "ran"
        LOG.info("[%d/%d] %s%s", self.index, self.total, title, " (done before, skipped)" if done else "")
        started = time.perf_counter()
        if not done:
            action()
        seconds = time.perf_counter() - started
        if not done:
            LOG.info("      done in %.1f s", seconds)
        entry = {"stage": name, "status": status, "seconds": round(seconds, 3), "finished": time.time()}
        logged = self.path.read_text() if self.path.exists() else ""
        atomic.write_text(self.path, logged + json.dumps(entry) + "\n")  # never a torn line for read_stage_log


def run_experiment(experiment: Experiment) -> Path:
    """Every stage of ``experiment``; returns the report's path."""
    import torchvision  # noqa: F401  (before the first EGL context: its triton import after Mesa's LLVM crashed)

    from human2locoman.experiment.report import write_report

    plan, out = experiment.plan, experiment.out
    out.mkdir(parents=True, exist_ok=True)
    _check_plan(experiment)
    atomic.write_text(out / PLAN_FILE, json.dumps(experiment.to_dict(), indent=1) + "\n")
    pretraining, shares, runs = experiment.pretraining, plan.human_shares, plan.runs
    stages = StageLog(out, total=int(plan.needs_human) + int(bool(shares)) + 1 + len(pretraining) + len(runs) + 2)

    if plan.needs_human:
        episodes = plan.human_episodes
        stages.run(
            "collect/human",
            f"scripted human demonstrations: {episodes}",
            _collected(experiment.human_dir(), episodes),
            partial(_collect, experiment, "human", episodes, experiment.human_dir(), experiment.seed),
        )
    if shares:
        stages.run(
            "collect/human-shares",
            f"human subsets for the data scaling: {', '.join(str(experiment.human_episodes(s)) for s in shares)}",
            all(_collected(experiment.human_dir(s), experiment.human_episodes(s)) for s in shares),
            partial(_link_human_shares, experiment),
        )
    sizes = plan.robot_sets
    stages.run(
        "collect/robot",
        f"scripted robot demonstrations: {sizes[-1]} (sets of {', '.join(map(str, sizes))})",
        _collected(experiment.robot_dir(), sizes[-1]) and all(_collected(experiment.robot_dir(n), n) for n in sizes),
        partial(_collect_robot, experiment),
    )
    for model, share in pretraining:
        run_dir = experiment.pretrain_dir(model, share)
        human = experiment.human_dir(share)
        stages.run(
            f"train/{run_dir.name}",
            f"pretraining {model} on {experiment.human_episodes(share)} human demonstrations",
            _trained(run_dir),
            partial(_train, experiment, model, "pretrain", human, run_dir),
        )
    for method, size in runs:
        stage = "finetune" if method.pretrained else "scratch"
        init = experiment.pretrain_dir(method.model, method.human_share) if method.pretrained else None
        run_dir = experiment.run_dir(method, size)
        stages.run(
            f"train/{experiment.label(method, size)}",
            f"training {method.label} on {size} robot demonstrations",
            _trained(run_dir),
            partial(_train, experiment, method.model, stage, experiment.robot_dir(size), run_dir, init),
        )
    run_dirs = {experiment.label(m, n): experiment.run_dir(m, n) for m, n in runs}
    stages.run(
        "evaluate",
        f"evaluating {len(run_dirs)} policies: {plan.rollouts} in- and {plan.ood_rollouts} out-of-distribution "
        "rollouts each",
        evaluated(experiment),
        partial(_evaluate, experiment, run_dirs),
    )
    report: list[Path] = []
    stages.run("report", "writing the report", False, lambda: report.append(write_report(out)))
    return report[0]


def _check_plan(experiment: Experiment) -> None:
    """A folder holds one experiment: its data settings, task, mode and seed must match the earlier run's, and
    its finished evaluation is replaced by one of other ``EVAL_KEYS`` only with ``overwrite``."""
    path = experiment.out / PLAN_FILE
    if not path.exists():
        return
    before = json.loads(path.read_text())
    now = experiment.to_dict()
    keys = [k for k in ("task", "mode", "seed") if before.get(k) != now[k]]
    earlier = {"select_margin": 0, "human_shares": [], **before.get("plan", {})}  # plan.json files of older versions
    keys += [f"plan.{k}" for k in DATA_KEYS if earlier.get(k) != now["plan"][k]]
    if keys:
        raise ConfigError(
            f"--out {experiment.out}: holds an experiment with other {', '.join(keys)}; use another --out"
        )
    from human2locoman.evaluation.report import JSON_FILE

    evaluation = experiment.out / EVAL_DIR / JSON_FILE
    changed = [f"plan.{k}" for k in EVAL_KEYS if earlier.get(k) != now["plan"][k]]
    if changed and evaluation.exists() and not experiment.overwrite:
        raise results_error(experiment.out, f"{evaluation}, of other {', '.join(changed)}")


def _collected(directory: Path, episodes: int) -> bool:
    return directory.is_dir() and len(list(directory.glob("episode_*.hdf5"))) >= episodes


def _trained(run_dir: Path) -> bool:
    return (run_dir / RESULT_FILE).exists()


def evaluated(experiment: Experiment) -> bool:
    """Evaluated when ``eval.json`` covers exactly the plan's runs with its rollout settings and is newer than
    each of their results."""
    from human2locoman.evaluation.report import JSON_FILE

    path = experiment.out / EVAL_DIR / JSON_FILE
    if not path.exists():
        return False
    plan = experiment.plan
    runs = plan.runs
    results = [experiment.run_dir(m, n) / RESULT_FILE for m, n in runs]
    if not all(r.exists() and r.stat().st_mtime_ns <= path.stat().st_mtime_ns for r in results):
        return False
    done = json.loads(path.read_text())
    settings = [key for key in EVAL_KEYS if key not in ("methods", "human_shares")]  # those two: the labels, below
    same = all(done["settings"].get(key) == getattr(plan, key) for key in settings)
    return same and [c["label"] for c in done["checkpoints"]] == [experiment.label(m, n) for m, n in runs]


def _collect(experiment: Experiment, body: str, episodes: int, out: Path, seed: int) -> None:
    from human2locoman.tasks.collect import CollectConfig, collect

    plan = experiment.plan
    noise = plan.robot_action_noise if body == "locoman" else 0.0
    config = CollectConfig(
        task=experiment.task, body=body, mode=experiment.mode, episodes=episodes, out=out, seed=seed,
        workers=plan.workers, fps=plan.fps, full_resolution=plan.full_resolution, progress=experiment.progress,
        action_noise=noise,
    )  # fmt: skip
    collect(config)
    if not _collected(out, episodes):
        have = len(list(out.glob("episode_*.hdf5")))
        raise DataError(out, f"only {have} of {episodes} scripted {body} demonstrations succeeded")


def _collect_robot(experiment: Experiment) -> None:
    """The largest robot set, then each smaller set as hard links to its first episodes (nested sets)."""
    sizes = experiment.plan.robot_sets
    source = experiment.robot_dir()
    _collect(experiment, "locoman", sizes[-1], source, experiment.seed + ROBOT_SEED_OFFSET)
    for size in sizes:
        _link_first(source, experiment.robot_dir(size), size)


def _link_human_shares(experiment: Experiment) -> None:
    """Each of the plan's ``human_shares`` of the human set: hard links to its first episodes."""
    for share in experiment.plan.human_shares:
        _link_first(experiment.human_dir(), experiment.human_dir(share), experiment.human_episodes(share))


def _link_first(source: Path, target: Path, count: int) -> None:
    """``target`` (made afresh: the stage's own output) with hard links (copies where linking fails) to the first
    ``count`` episodes of ``source``."""
    from human2locoman.data.episode import list_episodes

    if target.exists():
        shutil.rmtree(target)
    target.mkdir(parents=True)
    for episode in list_episodes(source)[:count]:
        try:
            os.link(episode, target / episode.name)
        except OSError:
            shutil.copy2(episode, target / episode.name)


def training_preset(model: str, stage: str, task: str, mode: str, training: str) -> dict[str, Any]:
    """The raw training config of ``model`` in ``stage`` (pretrain | finetune | scratch) for a preset family.

    MXT has a preset per stage; the other models have scratch presets, to which the stage's overlay
    (``_stage_pretrain`` / ``_stage_finetune``) is applied. Where a family lacks a model (HPT and MXT-Agg in
    ``quick``), the task's paper preset gets the family's sizes (``_quick``).
    """
    from human2locoman.training.presets import deep_merge, list_presets, resolve

    family = TASK_PRESETS.get(task, {}).get(mode, task) if training == "full" else training
    if model == "mxt":
        return resolve(f"mxt-{stage}-{family}")
    name = f"{model}-{family}"
    if name in list_presets():
        raw = resolve(name)
    else:
        paper = TASK_PRESETS.get(task, {}).get(mode, task)
        raw = deep_merge(resolve(f"{model}-{paper}"), resolve(f"_{training}"))
    return raw if stage == "scratch" else deep_merge(raw, resolve(f"_stage_{stage}"))


def run_config(experiment: Experiment, model: str, stage: str, init: Path | None = None) -> TrainConfig:
    """The ``TrainConfig`` of one training run: the family's preset, the plan's steps, lr scale and overrides."""
    from human2locoman.training.config import apply_overrides, train_config

    raw = training_preset(model, stage, experiment.task, experiment.mode, experiment.plan.training)
    plan = experiment.plan
    lr = float(raw["optimizer"]["lr"]) * plan.lr_scale
    overrides = [f"seed={experiment.seed}", f"optimizer.lr={lr:.6g}", *plan.train_overrides]
    steps = plan.pretrain_steps if stage == "pretrain" and plan.pretrain_steps is not None else plan.train_steps
    if steps is not None:
        overrides.append(f"steps={steps}")
        overrides += [f"{key}={min(int(raw.get(key, steps)), steps)}" for key in ("eval_every", "checkpoint_every")]
    if init is not None:
        overrides.append(f"init.checkpoint={final_checkpoint(init)}")
    if plan.select_rollouts and stage != "pretrain":
        overrides.append("keep_checkpoints=true")
    return train_config(apply_overrides(raw, overrides))


def _train(experiment: Experiment, model: str, stage: str, data: Path, run_dir: Path, init: Path | None = None) -> None:
    from human2locoman.training.trainer import Trainer

    config = run_config(experiment, model, stage, init)
    if run_dir.exists():
        shutil.rmtree(run_dir)  # an unfinished run (no result.json) starts over
    result = Trainer(config, [data], run_dir, progress=experiment.progress).fit()
    if experiment.plan.select_rollouts and stage != "pretrain":
        _select(experiment, run_dir)
    summary = {
        "model": model,
        "stage": stage,
        "data": str(data),
        "steps": result.steps,
        "losses": result.losses,
        "val_losses": {str(k): v for k, v in sorted(result.val_losses.items())},
        "best_val_loss": result.best_val_loss,
    }
    atomic.write_text(run_dir / RESULT_FILE, json.dumps(summary, indent=1) + "\n")


def _select(experiment: Experiment, run_dir: Path) -> None:
    """Choose the run's checkpoint by ``select_rollouts`` rollouts of each kept one (``selection.json``)."""
    from human2locoman.evaluation.selection import select_checkpoint, write_selection
    from human2locoman.training.trainer import kept_checkpoints

    plan = experiment.plan
    candidates = kept_checkpoints(run_dir)
    LOG.info(
        "choosing among %d checkpoints by %d rollouts each (margin %d)",
        len(candidates), plan.select_rollouts, plan.select_margin,
    )  # fmt: skip
    selection = select_checkpoint(
        candidates, _rollout_config(experiment), plan.select_rollouts, experiment.seed, plan.select_margin,
        plan.workers, experiment.progress,
    )  # fmt: skip
    LOG.info("chose step %d (successes by step: %s)", selection.step, selection.successes)
    write_selection(selection, run_dir)


def final_checkpoint(run_dir: Path) -> Path:
    """The checkpoint an experiment evaluates and finetunes from: the one chosen by rollouts where the run has a
    selection (``select_rollouts``), else the last, at the end of its schedule.

    Not the lowest validation loss (``checkpoints/best``): on this task validation loss did not predict
    closed-loop success (docs/cpu-recipe.md), and the recipe's cosine schedule ends in its smallest steps.
    """
    from human2locoman.evaluation.selection import read_selection
    from human2locoman.training.trainer import step_checkpoint

    selection = read_selection(run_dir)
    name = step_checkpoint(selection.step) if selection is not None else "last"
    return run_dir / "checkpoints" / name


def _rollout_config(experiment: Experiment) -> RolloutConfig:
    from human2locoman.evaluation.rollout import RolloutConfig

    plan = experiment.plan
    return RolloutConfig(
        task=experiment.task, mode=experiment.mode, fps=plan.fps, max_steps=plan.max_steps,
        replan_every=plan.replan_every,
    )  # fmt: skip


def _evaluate(experiment: Experiment, run_dirs: dict[str, Path]) -> None:
    from human2locoman.evaluation.evaluate import EvalConfig, evaluate
    from human2locoman.evaluation.report import write_report

    plan = experiment.plan
    config = EvalConfig(
        checkpoints={label: final_checkpoint(run_dir) for label, run_dir in run_dirs.items()},
        out=experiment.out / EVAL_DIR,
        rollout=_rollout_config(experiment),
        rollouts=plan.rollouts,
        ood_rollouts=plan.ood_rollouts,
        workers=plan.workers,
        seed=experiment.seed,
        videos=plan.videos,
        rerun=experiment.rerun,
        progress=experiment.progress,
    )
    write_report(evaluate(config), experiment.out / EVAL_DIR)
