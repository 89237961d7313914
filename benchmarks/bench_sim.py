"""Simulation throughput: env steps per second at 30 Hz (400 Hz physics + controller underneath) and the cost
of rendering alone. Prints the ``## Simulation`` section of benchmarks/RESULTS.md.

    .venv/bin/python benchmarks/bench_sim.py [--steps 60] [--runs 3]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import platform
import statistics
import sys
import time
from collections.abc import Callable

from human2locoman.sim.cameras import RenderConfig
from human2locoman.sim.env import EnvConfig, H2LEnv


def median_rate(work: Callable[[], None], count: int, runs: int) -> tuple[float, float]:
    """Median over ``runs`` of ``count`` calls of ``work`` per wall-clock second and per CPU second of this
    process (render threads included); the second is what a contended shared machine cannot distort."""
    wall, cpu = [], []
    for _ in range(runs):
        start, start_cpu = time.perf_counter(), time.process_time()
        for _ in range(count):
            work()
        wall.append(count / (time.perf_counter() - start))
        cpu.append(count / (time.process_time() - start_cpu))
    return statistics.median(wall), statistics.median(cpu)


def env_rates(config: EnvConfig, steps: int, runs: int) -> dict[str, tuple[float, float]]:
    """Steps/s with observations, steps/s of physics and control alone, and ms per observation render.

    Slow cases run fewer steps (about 2 s a run, at least 5 steps)."""
    env = H2LEnv(config)
    env.reset(seed=0)
    command = env.default_command()
    start = time.perf_counter()
    for _ in range(3):
        env.step(command)
    steps = max(5, min(steps, round(2.0 / ((time.perf_counter() - start) / 3))))
    out = {"env": median_rate(lambda: env.step(command), steps, runs)}

    env.agent.set_target(command)
    physics_per_step = config.physics_hz / config.fps
    physics = median_rate(env.agent.step, round(steps * physics_per_step), runs)
    out["physics"] = (physics[0] / physics_per_step, physics[1] / physics_per_step)
    out["render"] = median_rate(env.observation, steps, runs)
    env.close()
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=60)
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    quick = RenderConfig.quick()
    effects = RenderConfig(shadows=True, reflections=True, skybox=True, multisample=True, smooth_primitives=True)
    cases = [
        (
            "locoman unimanual-right, quick (main 120x320 + wrist 120x160)",
            EnvConfig.quick("locoman", "unimanual-right"),
        ),
        (
            "locoman unimanual-right, quick sizes with all effects on",
            EnvConfig("locoman", "unimanual-right", render=effects),
        ),
        ("locoman bimanual, quick (main only)", EnvConfig.quick("locoman", "bimanual")),
        ("human bimanual, quick (main 120x320)", EnvConfig.quick("human", "bimanual")),
        ("human bimanual, quick sizes with all effects on", EnvConfig("human", "bimanual", render=effects)),
        ("human bimanual, full (main 480x1280, 30 Hz)", EnvConfig("human", "bimanual", render=RenderConfig.full())),
    ]
    lines = [
        "## Simulation",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} CPU cores visible, Python {platform.python_version()}, "
        f"load average {os.getloadavg()[0]:.1f} at start (shared machine). Rendering: MuJoCo offscreen, "
        f"MUJOCO_GL={os.environ['MUJOCO_GL']} (llvmpipe on CPU).",
        f"Command: `.venv/bin/python benchmarks/bench_sim.py --steps {args.steps} --runs {args.runs}`; median of "
        f"{args.runs} runs of up to {args.steps} env steps at 30 Hz (13-14 physics steps of 400 Hz each).",
        f"Quick preset: {quick}.",
        "",
        "Each cell: wall clock / CPU time of this process. Rates are env steps per second.",
        "",
        "| case | env steps/s, observations rendered | physics + control only | observation render, ms |",
        "|---|---|---|---|",
    ]
    for label, config in cases:
        rates = env_rates(config, args.steps, args.runs)
        env_wall, env_cpu = rates["env"]
        physics_wall, physics_cpu = rates["physics"]
        render_ms = (1e3 / rates["render"][0], 1e3 / rates["render"][1])
        lines.append(
            f"| {label} | {env_wall:.1f} / {env_cpu:.1f} | {physics_wall:.1f} / {physics_cpu:.1f} "
            f"| {render_ms[0]:.2f} / {render_ms[1]:.2f} |"
        )
    lines += [
        "",
        f"Load average (1 min) at the end: {os.getloadavg()[0]:.1f}.",
        "Goal: >= 60 env steps/s for the robot unimanual quick case on 2 cores.",
    ]
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
