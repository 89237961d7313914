"""Rollouts per minute of ``h2l eval`` in one process and in a pool of worker processes.

A smoke-trained MXT (a few steps on synthetic episodes, made in a temporary directory) is rolled out on
toy collection, unimanual-right, for ``--max-steps`` steps each (no early stop: the policy does not solve
the task). Worker counts alternate run by run so both see the same machine load; a pool's start (process
spawn, imports, env and policy build) is part of its time, as in ``h2l eval``. Prints a markdown section.

    .venv/bin/python benchmarks/bench_eval.py --rollouts 4 --max-steps 120 --runs 3
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")


def make_checkpoint(root: Path) -> Path:
    import torch

    from human2locoman.data.synthetic import write_dataset
    from human2locoman.training.presets import load_preset
    from human2locoman.training.trainer import Trainer

    torch.set_num_threads(1)
    write_dataset(root / "robot", "locoman_unimanual_right", 3, 12, image_size=(32, 64), seed=0)
    config = load_preset("mxt-scratch-smoke", ["steps=3", "eval_every=3", "checkpoint_every=3"])
    Trainer(config, [root / "robot"], root / "run", progress=False).fit()
    return root / "run" / "checkpoints" / "last"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rollouts", type=int, default=4, help="rollouts per run (half in, half out of distribution)")
    parser.add_argument("--max-steps", type=int, default=120)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()

    from human2locoman.evaluation.evaluate import EvalConfig, evaluate
    from human2locoman.evaluation.rollout import RolloutConfig

    load_start = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        checkpoint = make_checkpoint(root)
        rollout = RolloutConfig(max_steps=args.max_steps)
        ood = args.rollouts // 2
        rates: dict[int, list[float]] = {w: [] for w in args.workers}
        per_rollout: dict[int, list[float]] = {w: [] for w in args.workers}
        for run in range(args.runs):
            for workers in args.workers:
                out = root / f"out-{run}-{workers}"
                config = EvalConfig(
                    {"smoke": checkpoint}, out, rollout, args.rollouts - ood, ood, workers=workers, progress=False
                )
                start = time.perf_counter()
                result = evaluate(config)
                minutes = (time.perf_counter() - start) / 60.0
                rates[workers].append(args.rollouts / minutes)
                per_rollout[workers].extend(r.seconds for r in result.checkpoints[0].records)
    load = os.getloadavg()[0]
    busy = f"load average {load_start:.1f} at the start, {load:.1f} at the end"
    lines = [
        "## Evaluation",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}, "
        f"{busy} (shared machine). MUJOCO_GL={os.environ['MUJOCO_GL']}.",
        f"Command: `.venv/bin/python benchmarks/bench_eval.py --rollouts {args.rollouts} --max-steps "
        f"{args.max_steps} --runs {args.runs}`.",
        f"Smoke-trained MXT, toy collection unimanual-right, {args.rollouts} rollouts of {args.max_steps} steps at "
        f"30 Hz per run (quick render preset, re-plan every 8 steps = its chunk); median of {args.runs} runs, "
        "worker counts interleaved.",
        "",
        "| workers | rollouts/min (wall, incl. start) | env steps/s (wall) | median s per rollout (in its worker) |",
        "|---|---|---|---|",
    ]
    for workers in args.workers:
        rate = statistics.median(rates[workers])
        lines.append(f"| {workers} | {rate:.1f} | {rate * args.max_steps / 60.0:.0f} | "
                     f"{statistics.median(per_rollout[workers]):.2f} |")  # fmt: skip
    base = statistics.median(rates[args.workers[0]])
    for workers in args.workers[1:]:
        lines.append("")
        lines.append(f"Speed-up of {workers} workers over {args.workers[0]}: "
                     f"{statistics.median(rates[workers]) / base:.2f}x (same runs).")  # fmt: skip
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
