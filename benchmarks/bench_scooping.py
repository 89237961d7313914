"""Scooping demonstrations: frames generated per second by the scripted human operator through the
teleoperation path (quick resolution, images rendered), beside the same env stepped with an idle command,
and the operator's success rate on in-distribution seeds (as ``h2l collect scripted`` runs them). Prints the
``## Scooping demonstrations`` section of benchmarks/RESULTS.md.

    .venv/bin/python benchmarks/bench_scooping.py [--runs 3] [--seeds 40]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import sys

from _common import RATES_TABLE, demonstration_rates, machine

from human2locoman.tasks.collect import CollectConfig, Demonstrator

MODES = ("unimanual-right", "unimanual-left")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--seeds", type=int, default=40)
    args = parser.parse_args()
    lines = [
        "## Scooping demonstrations",
        "",
        f"Machine: {machine()}. Command: `.venv/bin/python benchmarks/bench_scooping.py --runs {args.runs} "
        f"--seeds {args.seeds}`.",
        "Rates: median of runs (one episode per run, seeds 0, 1, ...), human, quick resolution, 30 Hz, images "
        f"rendered. Success: seeds 1000 .. {1000 + args.seeds - 1} (set `human`), no images.",
        "",
        *RATES_TABLE,
    ]
    for mode in MODES:
        demonstrator = Demonstrator(CollectConfig(task="scooping", body="human", mode=mode, progress=False))
        rates = demonstration_rates(demonstrator, args.runs)
        wins = sum(demonstrator.run(1000 + i).result.success for i in range(args.seeds))
        demonstrator.close()
        lines.append(rates.row(mode, f"{wins}/{args.seeds}"))
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
