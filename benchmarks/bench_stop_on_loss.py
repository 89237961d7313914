"""What ending lost rollouts early (``RolloutConfig.stop_on_loss``) saves, and that it changes no outcome.

A trained checkpoint (e.g. ``h2l demo``'s ``runs/demo/runs/mxt-pretrained-40/checkpoints/step_002000``) drives the
same in-distribution rollout seeds of toy collection unimanual-right with and without the early stop, the two
interleaved ``--runs`` times; prints successes, task score, environment steps and wall time per setting, and
whether every rollout's success and score agree. A policy that never loses its toy shows no saving.

    .venv/bin/python benchmarks/bench_stop_on_loss.py CHECKPOINT [--rollouts 16] [--seed 3] [--runs 2]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from _common import machine

os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--rollouts", type=int, default=16)
    parser.add_argument("--seed", type=int, default=3, help="base seed of the rollout seeds")
    parser.add_argument("--max-steps", type=int, default=360)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--runs", type=int, default=2)
    args = parser.parse_args()

    from human2locoman.evaluation.evaluate import EvalConfig, evaluate
    from human2locoman.evaluation.rollout import RolloutConfig

    seconds: dict[bool, list[float]] = {True: [], False: []}
    outcomes: dict[bool, list[tuple[int, int, int]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for run in range(args.runs):
            for stop in (True, False):
                rollout = RolloutConfig(max_steps=args.max_steps, stop_on_loss=stop)
                config = EvalConfig({"policy": args.checkpoint}, Path(tmp) / f"{run}-{stop}", rollout, args.rollouts,
                                    0, workers=args.workers, seed=args.seed, progress=False)  # fmt: skip
                start = time.perf_counter()
                records = evaluate(config).checkpoints[0].records
                seconds[stop].append(time.perf_counter() - start)
                outcomes[stop] = [(int(r.success), r.score, r.steps) for r in records]
    agree = all(a[:2] == b[:2] for a, b in zip(outcomes[True], outcomes[False], strict=True))
    lines = [
        "## Ending lost rollouts early",
        "",
        f"{machine()}. Command: `.venv/bin/python benchmarks/bench_stop_on_loss.py CHECKPOINT --rollouts "
        f"{args.rollouts} --seed {args.seed} --max-steps {args.max_steps} --workers {args.workers} --runs {args.runs}`;"
        f" median of {args.runs} interleaved runs.",
        "",
        "| stop_on_loss | successes | task score | environment steps | wall s (median) |",
        "|---|---|---|---|---|",
    ]
    for stop in (False, True):
        found = outcomes[stop]
        lines.append(f"| {stop} | {sum(o[0] for o in found)}/{len(found)} | {sum(o[1] for o in found)} | "
                     f"{sum(o[2] for o in found)} | {statistics.median(seconds[stop]):.1f} |")  # fmt: skip
    lines += ["", f"Every rollout's success and task score the same with and without: {agree}."]
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
