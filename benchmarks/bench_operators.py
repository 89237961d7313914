"""Scripted demonstrators of every paper task: success on seeds disjoint from those they were tuned on.

Runs ``Demonstrator.run`` (the episode loop of ``h2l collect scripted``, no images: the outcome is the same) for
the human and LocoMan in each paper task's mode (TC-Uni, TC-Bi, SO-Uni, SO-Bi, Scoop-Uni, Pour-Bi), clean (no
DART noise), on ``--seeds`` seeds from ``--seed`` (default 9000: the operators were tuned on seeds below 7000),
in ``--workers`` processes. Prints a markdown section for benchmarks/RESULTS.md with Wilson 95 % intervals.

    .venv/bin/python benchmarks/bench_operators.py [--seed 9000] [--seeds 12] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from multiprocessing import get_context

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman.evaluation.metrics import format_rate
from human2locoman.experiment.paper import PAPER_TASKS
from human2locoman.tasks.collect import CollectConfig, Demonstrator

BODIES = ("human", "locoman")


def outcomes(job: tuple[str, str, str, list[int]]) -> tuple[list[int], float]:
    """``(failed seeds, seconds per episode)`` of one task, body and mode over ``seeds``."""
    task, body, mode, seeds = job
    demonstrator = Demonstrator(CollectConfig(task=task, body=body, mode=mode, progress=False))
    started = time.perf_counter()
    try:
        failed = [seed for seed in seeds if not demonstrator.run(seed).result.success]
    finally:
        demonstrator.close()
    return failed, (time.perf_counter() - started) / len(seeds)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=9000)
    parser.add_argument("--seeds", type=int, default=12)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    seeds = list(range(args.seed, args.seed + args.seeds))
    jobs = [(t.task, body, t.mode, seeds) for t in PAPER_TASKS for body in BODIES]
    started = time.perf_counter()
    with get_context("spawn").Pool(args.workers) as pool:
        results = pool.map(outcomes, jobs, chunksize=1)
    lines = [
        "## Scripted demonstrators of every paper task",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}. Command: "
        f"`.venv/bin/python benchmarks/bench_operators.py --seed {args.seed} --seeds {args.seeds} "
        f"--workers {args.workers}` ({time.perf_counter() - started:.0f} s). Clean demonstrations (no DART noise), "
        f"seeds {seeds[0]}-{seeds[-1]}, disjoint from the seeds the operators were tuned on (below 7000).",
        "",
        "| task | body | mode | success (Wilson 95 %) | failed seeds | s per episode |",
        "|---|---|---|---|---|---|",
    ]
    for (task, body, mode, _), (failed, seconds) in zip(jobs, results, strict=True):
        short = next(t.short for t in PAPER_TASKS if (t.task, t.mode) == (task, mode))
        rate = format_rate(len(seeds) - len(failed), len(seeds))
        lines.append(f"| {short} | {body} | {mode} | {rate} | {', '.join(map(str, failed)) or '-'} | {seconds:.1f} |")
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
