"""Scooping demonstrations: frames generated per second by the scripted human operator through the
teleoperation path (quick resolution, images rendered), beside the same env stepped with an idle command,
and the operator's success rate on in-distribution seeds (no images). Prints the ``## Scooping
demonstrations`` section of benchmarks/RESULTS.md.

    .venv/bin/python benchmarks/bench_scooping.py [--runs 3] [--seeds 40]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import platform
import statistics
import sys
import time

import numpy as np

from human2locoman.tasks.collect import CollectConfig, Demonstrator
from human2locoman.tasks.operators import make_operator
from human2locoman.teleop.mapping import HumanMapper
from human2locoman.teleop.robots import EnvRobot
from human2locoman.teleop.xr import UnifiedFrame

MODES = ("unimanual-right", "unimanual-left")


def succeeds(demonstrator: Demonstrator, seed: int) -> bool:
    """One demonstration of ``seed`` without images (as ``Demonstrator.run`` drives it)."""
    env, task = demonstrator.env, demonstrator.task
    plan = task.sample_episode(seed)
    robot = EnvRobot(env, plan.object_poses)
    robot.reset(seed)
    operator = make_operator(task, plan, env)
    mapper = HumanMapper()
    first = operator.frame(0.0)
    unified = UnifiedFrame.from_head(first.head)
    mapper.reset(robot.default_command(), unified.apply(first))
    monitor = task.monitor()
    for k in range(int(np.ceil(operator.duration_s * env.config.fps))):
        robot.step(mapper(unified.apply(operator.frame(k / env.config.fps))), images=False)
        monitor.update(*task.conditions(env, plan))
    return monitor.result().success


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--seeds", type=int, default=40)
    args = parser.parse_args()
    lines = [
        "## Scooping demonstrations",
        "",
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores (shared), Python "
        f"{sys.version.split()[0]}. Command: `.venv/bin/python benchmarks/bench_scooping.py --runs {args.runs} "
        f"--seeds {args.seeds}`.",
        "Rates: median of runs (one episode per run, seeds 0, 1, ...), human, quick resolution, 30 Hz, images "
        f"rendered. Success: seeds 1000 .. {1000 + args.seeds - 1} (set `human`), no images.",
        "",
        "| mode | demonstration frames/s | idle env frames/s | successes |",
        "|---|---|---|---|",
    ]
    for mode in MODES:
        demonstrator = Demonstrator(CollectConfig(task="scooping", body="human", mode=mode, progress=False))
        demo, idle = [], []
        for seed in range(args.runs):
            start = time.perf_counter()
            outcome = demonstrator.run(seed)
            demo.append(outcome.steps / (time.perf_counter() - start))
            env = demonstrator.env
            env.reset(seed=seed)
            command = env.default_command()
            start = time.perf_counter()
            for _ in range(outcome.steps):
                env.step(command)
            idle.append(outcome.steps / (time.perf_counter() - start))
        wins = sum(succeeds(demonstrator, 1000 + i) for i in range(args.seeds))
        demonstrator.close()
        lines.append(
            f"| {mode} | {statistics.median(demo):.0f} | {statistics.median(idle):.0f} | {wins}/{args.seeds} |"
        )
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
