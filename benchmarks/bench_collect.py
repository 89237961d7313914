"""Demonstration generation: frames/s of scripted toy-collection demonstrations at the quick resolution.

Runs ``collect`` (TC-Uni right, JPEG, 30 Hz, 120x320 main view, 120x160 wrist for the robot) for the human
with 1 and 2 worker processes and for the robot with 2, three times each, then the 20-seed
in-distribution success rate of each operator in each mode. Prints a markdown section for
benchmarks/RESULTS.md.
"""

from __future__ import annotations

import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman.tasks.collect import CollectConfig, Demonstrator, collect

EPISODES = 4
REPEATS = 3
RATE_SEEDS = 20


def frames_per_second(body: str, workers: int) -> tuple[float, float, float | None]:
    """Medians over ``REPEATS`` runs of ``EPISODES`` demonstrations: frames per wall second, wall seconds per
    trajectory, and (one process only: the CPU time is this process's) frames per CPU second."""
    rates, per_episode, per_cpu = [], [], []
    for _ in range(REPEATS):
        with tempfile.TemporaryDirectory() as out:
            config = CollectConfig(body=body, episodes=EPISODES, out=Path(out), workers=workers, progress=False)
            start, cpu = time.perf_counter(), time.process_time()
            entries = collect(config)
            elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
        frames = sum(e["steps"] for e in entries)
        rates.append(frames / elapsed)
        per_episode.append(elapsed / sum(1 for e in entries if e["success"]))
        per_cpu.append(frames / cpu)
    return (
        statistics.median(rates),
        statistics.median(per_episode),
        statistics.median(per_cpu) if workers == 1 else None,
    )


def success_rate(body: str, mode: str) -> float:
    demonstrator = Demonstrator(CollectConfig(body=body, mode=mode))
    try:
        return sum(demonstrator.run(seed).result.success for seed in range(RATE_SEEDS)) / RATE_SEEDS
    finally:
        demonstrator.close()


def main() -> None:
    lines = [
        "## Demonstration generation",
        "",
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs (shared), Python "
        f"{sys.version.split()[0]}. Command: `.venv/bin/python benchmarks/bench_collect.py`.",
        f"TC-Uni right, quick resolution (JPEG), 30 Hz, {EPISODES} demonstrations per run, "
        f"median of {REPEATS} runs (process start-up and env build included).",
        "",
        "| embodiment | workers | frames/s (wall) | frames/CPU-s | s per trajectory | 300 trajectories |",
        "|---|---|---|---|---|---|",
    ]
    for body, workers in (("human", 1), ("human", 2), ("locoman", 1), ("locoman", 2)):
        fps, seconds, cpu = frames_per_second(body, workers)
        per_cpu = "-" if cpu is None else f"{cpu:.0f}"
        lines.append(f"| {body} | {workers} | {fps:.0f} | {per_cpu} | {seconds:.2f} | {300 * seconds / 60:.1f} min |")
    lines += ["", f"Operator success on {RATE_SEEDS} in-distribution seeds (0..{RATE_SEEDS - 1}):", ""]
    lines += ["| embodiment | unimanual-right | unimanual-left | bimanual |", "|---|---|---|---|"]
    for body in ("human", "locoman"):
        rates = [f"{100 * success_rate(body, mode):.0f}%" for mode in ("unimanual-right", "unimanual-left", "bimanual")]
        lines.append(f"| {body} | {' | '.join(rates)} |")
    lines += [
        "",
        f"Load average at the end: {os.getloadavg()[0]:.1f} (the machine is shared; wall rates include waiting).",
    ]
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
