"""Shoe-rack demonstrations: frames generated per second by the scripted human operator through the
teleoperation path (quick resolution, images rendered), beside the same env stepped with an idle command.
Prints the ``## Shoe rack demonstrations`` section of benchmarks/RESULTS.md.

    .venv/bin/python benchmarks/bench_shoe_rack.py [--runs 3]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import sys

from _common import RATES_TABLE, demonstration_rates, machine

from human2locoman.tasks.collect import CollectConfig, Demonstrator


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    lines = [
        "## Shoe rack demonstrations",
        "",
        f"Machine: {machine()}. Command: `.venv/bin/python benchmarks/bench_shoe_rack.py --runs {args.runs}`.",
        "Median of runs (one episode per run, seeds 0, 1, ...), human, quick resolution, 30 Hz, images rendered.",
        "",
        *RATES_TABLE,
    ]
    for mode in ("bimanual", "unimanual-right"):
        demonstrator = Demonstrator(CollectConfig(task="shoe_rack", body="human", mode=mode, progress=False))
        rates = demonstration_rates(demonstrator, args.runs)
        demonstrator.close()
        lines.append(rates.row(mode, f"{rates.successes}/{args.runs}"))
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
