"""``h2l experiment``: the paper's experiment (Table II) in the bundled simulation, resumable."""

from __future__ import annotations

import argparse
import logging
from dataclasses import replace
from pathlib import Path
from typing import Any

from human2locoman import outdir
from human2locoman.contract import MODES
from human2locoman.errors import ConfigError
from human2locoman.experiment.plan import PLANS

LOG = logging.getLogger(__name__)
QUIET_LOGGERS = ("OpenGL", "human2locoman.teleop.recorder")
"""Loggers kept to warnings: PyOpenGL's accelerator notice and one line per recorded demonstration."""


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "experiment",
        help="reproduce the paper's experiment in simulation: data, HIT / MXT scratch / MXT pretrained, evaluation",
        description="Collect scripted human and robot demonstrations, train every method on the smaller and larger "
        "robot set, evaluate them in and out of distribution and write a Table II report with plots into --out. "
        "A rerun skips the stages whose outputs exist.",
    )
    parser.add_argument("--task", default=None, help="task name (default: toy_collection)")
    parser.add_argument("--mode", default=None, choices=MODES, help="operation mode (default: unimanual-right)")
    parser.add_argument(
        "--all", action="store_true",
        help="the paper's six tasks (TC-Uni, TC-Bi, SO-Uni, SO-Bi, Scoop-Uni, Pour-Bi), each in --out/<task>, "
        "and one Table II summary, --out/table2.md",
    )  # fmt: skip
    parser.add_argument("--preset", default="quick", choices=sorted(PLANS), help="experiment size (default: quick)")
    parser.add_argument(
        "--out", type=Path, default=None, help="output folder (default: runs/experiment-TASK-MODE, with --all "
        "runs/experiment-all)"
    )  # fmt: skip
    parser.add_argument("--ablation", action="store_true", help="also HPT and MXT-Agg, scratch and pretrained")
    parser.add_argument(
        "--human-shares", type=_shares, default=(), metavar="S[,S...]",
        help="the data scaling: each pretrained method again, pretrained on these fractions of the human set (in "
        "(0, 1), e.g. 0.25,0.5) and finetuned on the largest robot set",
    )  # fmt: skip
    parser.add_argument(
        "--overwrite", action="store_true", help="redo the evaluation of an earlier run of another plan in --out"
    )
    parser.add_argument("--seed", type=int, default=0, help="base seed of data, training and rollouts (default: 0)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.add_argument("--rerun", action="store_true", help="each filmed rollout also as a Rerun .rrd beside its mp4")
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    quiet_logs()
    if args.all:
        return run_all(args)
    from human2locoman.experiment.plan import get_plan
    from human2locoman.experiment.run import Experiment, run_experiment
    from human2locoman.tasks.registry import load_config

    args.task, args.mode = args.task or "toy_collection", args.mode or "unimanual-right"
    out = args.out or Path("runs") / f"experiment-{args.task}-{args.mode}"
    with outdir.claim(out):  # resumable: finished stages are skipped, a finished evaluation kept (run.py)
        load_config(args.task, None)  # an unknown task fails here, in one line
        plan = replace(get_plan(args.preset, task=args.task, mode=args.mode, ablation=args.ablation),
                       human_shares=args.human_shares)  # fmt: skip
        experiment = Experiment(plan, args.task, args.mode, out, args.seed, not args.no_progress, args.overwrite,
                                args.rerun)  # fmt: skip
        log_outputs(out, run_experiment(experiment))
    return 0


def _shares(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected fractions such as 0.25,0.5, got {text!r}") from None


def run_all(args: argparse.Namespace) -> int:
    """Every task of the paper into ``--out`` (resumable task by task, stage by stage) and the summary."""
    from human2locoman.experiment.suite import run_suite, suite

    if args.task is not None or args.mode is not None or args.human_shares:
        raise ConfigError(
            "--all runs every task of the paper in its own mode: leave out --task and --mode (and --human-shares, "
            "the data scaling of one task's experiment)"
        )
    out = args.out or Path("runs") / "experiment-all"
    with outdir.claim(out):
        experiments = suite(args.preset, out, ablation=args.ablation, seed=args.seed, progress=not args.no_progress,
                            overwrite=args.overwrite, rerun=args.rerun)  # fmt: skip
        summary = run_suite(experiments, out)
    for experiment in experiments:
        LOG.info("report:  %s", experiment.out / "report.md")
    LOG.info("summary: %s", summary)
    return 0


def quiet_logs() -> None:
    """No INFO chatter from the simulation's libraries."""
    for name in QUIET_LOGGERS:
        logging.getLogger(name).setLevel(logging.WARNING)


def log_outputs(out: Path, report: Path) -> None:
    """Where a finished experiment wrote everything."""
    LOG.info("data:    %s (scripted demonstrations, HDF5)", out / "data")
    LOG.info("runs:    %s (checkpoints, TensorBoard logs)", out / "runs")
    LOG.info("eval:    %s (rollouts, summary)", out / "eval")
    for video in sorted((out / "eval" / "videos").glob("*.mp4")):
        LOG.info("video:   %s", video)
    LOG.info("report:  %s", report)
