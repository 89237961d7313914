"""``h2l demo``: the smallest complete version of the learning loop, end to end.

Stages: write human and robot episodes (generated: the simulated tasks with scripted operators are still to
come), validate them, pretrain MXT on the human episodes, finetune it on the robot episodes (trunk from the
pretrained checkpoint), train the same model from scratch on the robot episodes, and write a report comparing
the two on the robot validation split.
"""

from __future__ import annotations

import argparse
import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from human2locoman.errors import ConfigError, DataError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class DemoPlan:
    """Sizes of one demo preset; the training presets are ``mxt-{pretrain,finetune,scratch}-{name}``."""

    name: str
    human_episodes: int
    robot_episodes: int
    episode_length: int
    image_size: tuple[int, int]
    human: str = "human_unimanual_right"
    robot: str = "locoman_unimanual_right"

    def __post_init__(self) -> None:
        if min(self.human_episodes, self.robot_episodes) < 2:
            raise ConfigError(f"demo preset {self.name}: needs at least 2 episodes per embodiment (train + val)")
        if self.episode_length < 2:
            raise ConfigError(f"demo preset {self.name}: episode_length must be >= 2")


PLANS = {
    "smoke": DemoPlan("smoke", human_episodes=4, robot_episodes=4, episode_length=12, image_size=(32, 64)),
    "quick": DemoPlan("quick", human_episodes=24, robot_episodes=8, episode_length=90, image_size=(120, 320)),
}


@dataclass
class StageTimer:
    """Logs a numbered stage with its wall time."""

    total: int
    index: int = 0

    def start(self, title: str) -> float:
        self.index += 1
        log.info("[%d/%d] %s", self.index, self.total, title)
        return time.perf_counter()

    @staticmethod
    def done(started: float) -> None:
        log.info("      done in %.1f s", time.perf_counter() - started)


def run_demo(plan: DemoPlan, out: Path, *, seed: int = 0, progress: bool = True) -> Path:
    """Run every stage into ``out``; returns the report's path."""
    from human2locoman.data import synthetic, validate
    from human2locoman.training.presets import load_preset
    from human2locoman.training.trainer import Trainer

    out.mkdir(parents=True, exist_ok=True)
    human_dir, robot_dir, runs = out / "data" / "human", out / "data" / "robot", out / "runs"
    timer = StageTimer(total=5)

    started = timer.start(f"writing {plan.human_episodes} human and {plan.robot_episodes} robot episodes")
    synthetic.write_dataset(
        human_dir, plan.human, plan.human_episodes, plan.episode_length, image_size=plan.image_size, seed=seed
    )
    synthetic.write_dataset(
        robot_dir, plan.robot, plan.robot_episodes, plan.episode_length, image_size=plan.image_size, seed=seed + 1
    )
    problems = validate.check_path(human_dir) + validate.check_path(robot_dir)
    if problems:
        raise DataError(problems[0].path, f"generated episodes failed validation: {problems[0]}")
    timer.done(started)

    def train(stage: str, data: Path, init: Path | None = None) -> Any:
        overrides = [f"seed={seed}"] + ([f"init.checkpoint={init}"] if init else [])
        config = load_preset(f"mxt-{stage}-{plan.name}", overrides)
        return Trainer(config, [data], runs / stage, progress=progress).fit()

    started = timer.start("pretraining MXT on the human episodes")
    pretrain = train("pretrain", human_dir)
    timer.done(started)
    started = timer.start("finetuning on the robot episodes (trunk from the pretrained checkpoint)")
    finetune = train("finetune", robot_dir, runs / "pretrain" / "checkpoints" / "best")
    timer.done(started)
    started = timer.start("training from scratch on the robot episodes (the comparison)")
    scratch = train("scratch", robot_dir)
    timer.done(started)

    started = timer.start("writing the report")
    report = write_report(out, plan, {"pretrain": pretrain, "finetune": finetune, "scratch": scratch})
    timer.done(started)
    return report


def write_report(out: Path, plan: DemoPlan, results: dict[str, Any]) -> Path:
    """A markdown report with the validation curves of each run (``results``: stage -> TrainResult)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(6, 3.5))
    for stage, result in results.items():
        steps = sorted(result.val_losses)
        axis.plot(steps, [result.val_losses[s] for s in steps], marker="o", label=stage)
    axis.set_xlabel("step")
    axis.set_ylabel("validation loss")
    axis.legend()
    figure.tight_layout()
    plot = out / "validation_loss.png"
    figure.savefig(plot, dpi=120)
    plt.close(figure)

    finetune, scratch = results["finetune"].best_val_loss, results["scratch"].best_val_loss
    lines = [
        f"# h2l demo ({plan.name})",
        "",
        f"Human episodes: {plan.human_episodes} x {plan.episode_length} frames ({plan.human}); "
        f"robot episodes: {plan.robot_episodes} x {plan.episode_length} frames ({plan.robot}); "
        f"images {plan.image_size[0]}x{plan.image_size[1]}. Episodes are generated (`data/synthetic.py`).",
        "",
        "| run | steps | best validation loss |",
        "|---|---|---|",
    ]
    for stage, result in results.items():
        best = "n/a" if result.best_val_loss is None else f"{result.best_val_loss:.4f}"
        lines.append(f"| {stage} | {result.steps} | {best} |")
    if finetune is not None and scratch is not None:
        verdict = "lower" if finetune < scratch else "not lower"
        lines += [
            "",
            f"Finetuning from the human-pretrained trunk gave a {verdict} robot validation loss than scratch.",
        ]
    lines += ["", f"![validation loss]({plot.name})", ""]
    report = out / "report.md"
    report.write_text("\n".join(lines))
    return report


def _handler(args: argparse.Namespace) -> int:
    plan = PLANS[args.preset]
    out = Path(args.out)
    report = run_demo(plan, out, seed=args.seed, progress=not args.no_progress)
    log.info("episodes:    %s", out / "data")
    log.info("runs:        %s (checkpoints, TensorBoard logs)", out / "runs")
    log.info("report:      %s", report)
    return 0


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("demo", help="run the main job end to end on generated episodes")
    parser.add_argument("--preset", choices=sorted(PLANS), default="quick", help="size of the run (default: quick)")
    parser.add_argument("--out", default="runs/demo", help="output folder (default: runs/demo)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.set_defaults(func=_handler)
