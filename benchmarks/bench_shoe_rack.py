"""Shoe-rack demonstrations: frames generated per second by the scripted human operator through the
teleoperation path (quick resolution, images rendered), beside the same env stepped with an idle command.
Prints the ``## Shoe rack demonstrations`` section of benchmarks/RESULTS.md.

    .venv/bin/python benchmarks/bench_shoe_rack.py [--runs 3]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import platform
import statistics
import sys
import time

from human2locoman.tasks.collect import CollectConfig, Demonstrator


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    lines = [
        "## Shoe rack demonstrations",
        "",
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores (shared), Python "
        f"{sys.version.split()[0]}. Command: `.venv/bin/python benchmarks/bench_shoe_rack.py --runs {args.runs}`.",
        "Median of runs (one episode per run, seeds 0, 1, ...), human, quick resolution, 30 Hz, images rendered.",
        "",
        "| mode | demonstration frames/s | idle env frames/s | successes |",
        "|---|---|---|---|",
    ]
    for mode in ("bimanual", "unimanual-right"):
        demonstrator = Demonstrator(CollectConfig(task="shoe_rack", body="human", mode=mode, progress=False))
        demo, idle, wins = [], [], 0
        for seed in range(args.runs):
            start = time.perf_counter()
            outcome = demonstrator.run(seed)
            demo.append(outcome.steps / (time.perf_counter() - start))
            wins += outcome.result.success
            env = demonstrator.env
            env.reset(seed=seed)
            command = env.default_command()
            start = time.perf_counter()
            for _ in range(outcome.steps):
                env.step(command)
            idle.append(outcome.steps / (time.perf_counter() - start))
        demonstrator.close()
        lines.append(f"| {mode} | {statistics.median(demo):.0f} | {statistics.median(idle):.0f} | {wins}/{args.runs} |")
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
