"""``h2l eval``: closed-loop rollouts of one or more checkpoints on a simulated task, with a report."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import Any

from human2locoman import outdir

LOG = logging.getLogger(__name__)


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "eval",
        help="evaluate checkpoints by closed-loop rollouts in the simulation",
        description="Roll out each checkpoint on in- and out-of-distribution objects; write eval.json, "
        "summary.md, substeps.png and videos into --out (one that holds a report needs --overwrite).",
    )
    parser.add_argument("--checkpoint", nargs="+", required=True, metavar="CKPT",
                        help="checkpoint directories, each PATH or LABEL=PATH")  # fmt: skip
    parser.add_argument("--task", default="toy_collection", help="task name (default: toy_collection)")
    parser.add_argument("--task-config", type=Path, default=None, help="a task YAML instead of the bundled one")
    parser.add_argument("--mode", default="unimanual-right", help="unimanual-right | unimanual-left | bimanual")
    parser.add_argument("--rollouts", type=int, default=24, help="in-distribution rollouts each (default: 24)")
    parser.add_argument("--ood-rollouts", type=int, default=12, help="out-of-distribution rollouts each (default: 12)")
    parser.add_argument("--workers", type=int, default=1, help="rollout processes (default: 1)")
    parser.add_argument("--seed", type=int, default=0, help="base seed of the rollout seeds (default: 0)")
    parser.add_argument("--videos", type=int, default=0, help="film the first N in-distribution rollouts of each")
    parser.add_argument("--rerun", action="store_true", help="each filmed rollout also as a Rerun .rrd beside its mp4")
    parser.add_argument("--val-data", type=Path, default=None, help="episode directory for the validation loss")
    parser.add_argument("--max-steps", type=int, default=360, help="control steps per rollout at most (default: 360)")
    parser.add_argument("--fps", type=float, default=30.0, help="control rate in Hz, as the training data's (30)")
    parser.add_argument(
        "--replan", type=int, default=None, help="re-plan every K steps (default: the checkpoint's replan_every)"
    )
    parser.add_argument("--ensemble", type=float, default=None, metavar="M",
                        help="temporal ensembling, weights exp(-M i) (default: off)")  # fmt: skip
    parser.add_argument(
        "--run-lost",
        action="store_true",
        help="run a lost episode (an object fallen off its support: Task.lost) on to --max-steps",
    )
    parser.add_argument("--device", default="cpu", help="torch device for the policies (default: cpu)")
    parser.add_argument("--out", type=Path, required=True, help="directory for the report")
    parser.add_argument("--overwrite", action="store_true", help="replace the report of an earlier run in --out")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=run_eval)


def run_eval(args: argparse.Namespace) -> int:
    from human2locoman.evaluation.report import JSON_FILE

    with outdir.claim(args.out, results=(JSON_FILE,), overwrite=args.overwrite):
        return _evaluate(args)


def _evaluate(args: argparse.Namespace) -> int:
    from human2locoman.evaluation.evaluate import EvalConfig, evaluate, label_checkpoints
    from human2locoman.evaluation.report import write_report
    from human2locoman.evaluation.rollout import RolloutConfig

    rollout = RolloutConfig(
        task=args.task,
        mode=args.mode,
        fps=args.fps,
        max_steps=args.max_steps,
        replan_every=args.replan,
        ensemble_decay=args.ensemble,
        stop_on_loss=not args.run_lost,
        task_config=args.task_config,
        device=args.device,
    )
    config = EvalConfig(
        checkpoints=label_checkpoints(args.checkpoint),
        out=args.out,
        rollout=rollout,
        rollouts=args.rollouts,
        ood_rollouts=args.ood_rollouts,
        workers=args.workers,
        seed=args.seed,
        videos=args.videos,
        rerun=args.rerun,
        val_data=args.val_data,
        progress=not args.no_progress,
    )
    result = evaluate(config)
    paths = write_report(result, args.out)
    for c in result.checkpoints:
        rates = ", ".join(
            f"{split} SR {100 * m.success_rate:.0f}% TS {m.task_score}/{m.max_task_score}"
            for split, m in c.metrics.items()
            if m.rollouts
        )
        LOG.info("eval: %s: %s", c.label, rates)
    LOG.info("eval: wrote %s and %s", paths["json"], paths["markdown"])
    return 0
