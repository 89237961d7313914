"""Control-loop jitter of the policy runner with a real MXT running; prints a markdown section.

MXT at the quick preset's size (``mxt-scratch-quick``: paper model widths, main 60x160 + wrist 60x80,
chunk 20), random weights, identity statistics, LocoMan unimanual-right, on a kinematic robot (the
loop's own cost is the runner's, so the jitter is what inference does to it). 60 Hz, ``--seconds`` per
run, ``--runs`` runs per variant interleaved; per run the p99 of ``|period - 1/60 s|``, the median over
runs is reported. Variants: inference on the runner's background thread or in its own process
(``deploy.policy_process``), each with whole chunks (k = h) and with k = 1 plus temporal ensembling
(inference back to back); the baseline: synchronous inference (k = h), the control tick waits for it.

    .venv/bin/python benchmarks/bench_runner.py --runs 3 --seconds 6
"""

from __future__ import annotations

import argparse
import functools
import os
import platform
import statistics
import sys

import numpy as np
import torch
from _common import identity_statistics

from human2locoman.deploy.policy_process import ProcessPolicy
from human2locoman.deploy.runner import ChunkPolicy, PolicyRunner, RunnerConfig
from human2locoman.embodiments import default_registry
from human2locoman.policy.inference import InferencePolicy
from human2locoman.policy.registry import build_policy
from human2locoman.teleop.robots import KinematicRobot
from human2locoman.training.presets import load_preset

EMBODIMENT = "locoman_unimanual_right"
PRESET = "mxt-scratch-quick"
FPS = 60.0
VARIANTS = {  # name: (replan_every or None for the chunk size, ensemble decay, where inference runs)
    "thread, k = h": (None, None, "thread"),
    "thread, k = 1, ensembling m = 0.01": (1, 0.01, "thread"),
    "process, k = h": (None, None, "process"),
    "process, k = 1, ensembling m = 0.01": (1, 0.01, "process"),
    "synchronous, k = h (baseline)": (None, None, "tick"),
    "no network: an instant constant chunk (the machine's floor)": (None, None, "instant"),
}


class ConstantChunk:
    """A policy that costs nothing: what the loop's jitter is without inference."""

    def __init__(self, chunk: int) -> None:
        self.chunk = {"body": np.zeros((chunk, 6)), "eef": np.zeros((chunk, 12)), "gripper": np.ones((chunk, 2))}

    def predict_chunk(self, observation: object) -> dict[str, np.ndarray]:
        return self.chunk


def quick_inference(threads: int) -> InferencePolicy:
    """The policy process's factory."""
    torch.set_num_threads(threads)
    return quick_mxt()[0]


def quick_mxt() -> tuple[InferencePolicy, int]:
    config = load_preset(PRESET)
    sizes, chunk = config.data.image_sizes, config.data.chunk_size
    torch.manual_seed(0)
    policy = build_policy(
        config.model.name,
        config.model.config,
        embodiments=[default_registry()[EMBODIMENT]],
        image_sizes=sizes,
        chunk_size=chunk,
    )
    return InferencePolicy(policy, identity_statistics(EMBODIMENT), EMBODIMENT, sizes), chunk


def one_run(policies: dict[str, ChunkPolicy], chunk: int, variant: str, seconds: float) -> dict[str, float]:
    replan, decay, where = VARIANTS[variant]
    embodiment = default_registry()[EMBODIMENT]
    robot = KinematicRobot(embodiment, image_size=(480, 1280))
    config = RunnerConfig(fps=FPS, replan_every=replan or chunk, ensemble_decay=decay, background=where != "tick")
    runner = PolicyRunner(policies[where], robot, embodiment, config)
    runner.reset(0)
    stats = runner.run(round(seconds * FPS))
    runner.close()
    deviation = stats.period_deviation(FPS)
    return {
        "p99_ms": 1e3 * stats.p99_period_deviation(FPS),
        "max_ms": 1e3 * float(deviation.max()),
        "inference_ms": 1e3 * statistics.median(stats.inference_seconds),
        "chunks": stats.chunks,
        "held": stats.held_ticks / stats.ticks,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=6.0)
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads of the inference")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    inference, chunk = quick_mxt()
    process = ProcessPolicy(functools.partial(quick_inference, args.threads))
    policies: dict[str, ChunkPolicy] = {
        "thread": inference,
        "tick": inference,
        "process": process,
        "instant": ConstantChunk(chunk),
    }
    first = KinematicRobot(default_registry()[EMBODIMENT], image_size=(480, 1280)).reset(0)
    for policy in (inference, process):
        policy.predict_chunk(first)
    results: dict[str, list[dict[str, float]]] = {name: [] for name in VARIANTS}
    for _ in range(args.runs):
        for name in VARIANTS:
            results[name].append(one_run(policies, chunk, name, args.seconds))
    process.close()
    command = " ".join(["benchmarks/bench_runner.py", *sys.argv[1:]])
    lines = [
        "## Policy runner",
        "",
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores (shared), torch "
        f"{torch.__version__}, {args.threads} inference thread(s). Command: `.venv/bin/python {command}`.",
        f"MXT `{PRESET}` (random weights, chunk h = {chunk}), raw 480x1280 + 480x640 images in, kinematic "
        f"robot, {FPS:g} Hz for {args.seconds:g} s per run; median over {args.runs} interleaved runs.",
        "",
        "| variant | p99 period deviation (ms) | max deviation (ms) | inference (ms) | chunks | held ticks |",
        "|---|---|---|---|---|---|",
    ]
    for name, runs in results.items():

        def med(key: str, runs: list[dict[str, float]] = runs) -> float:
            return statistics.median(r[key] for r in runs)

        lines.append(
            f"| {name} | {med('p99_ms'):.2f} | {med('max_ms'):.2f} | {med('inference_ms'):.1f} | "
            f"{med('chunks'):.0f} | {100 * med('held'):.1f} % |"
        )
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
