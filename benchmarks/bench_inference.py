"""Inference latency of one action chunk and parameter counts per part; prints a markdown section.

MXT (paper defaults), LocoMan unimanual-right, chunk 60, batch 1: ``InferencePolicy.predict_chunk``
end to end (raw uint8 images at the recorded 480x1280 / 480x640, resized, normalised; physical units
out), median of ``--runs`` calls after warm-up, fp32 vs bf16 autocast, channels_last off / on, at
the small training size (main 120x320 + wrist 120x160) and at the full size (480x1280 + 480x640).

    .venv/bin/python benchmarks/bench_inference.py --runs 20
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time

import numpy as np
import torch

from human2locoman.data import representation
from human2locoman.data.statistics import ModalityStats, Statistics
from human2locoman.embodiments import default_registry
from human2locoman.policy.inference import InferencePolicy
from human2locoman.policy.registry import available_policies, build_policy

EMBODIMENT = "locoman_unimanual_right"
CHUNK = 60
SIZES = {"small": {"main": (120, 320), "wrist": (120, 160)}, "full": {"main": (480, 1280), "wrist": (480, 640)}}
REFERENCE_MS = {"small": 86, "full": 658}
GOAL_MS = {"small": 30, "full": 300}
VARIANTS = (  # (backbone_norm, channels_last, precisions)
    ("group", False, ("fp32", "bf16")),
    ("group", True, ("fp32", "bf16")),
    ("frozen_batch", True, ("fp32", "bf16")),
)


def identity_statistics() -> Statistics:
    embodiment = default_registry()[EMBODIMENT]
    stats = {}
    for kind, layouts in (("obs", embodiment.modalities.proprio), ("action", embodiment.modalities.actions)):
        for layout in layouts:
            dim = representation.learning_dim(layout)
            stats[f"{kind}.{layout.name}"] = ModalityStats(np.zeros(dim, np.float32), np.ones(dim, np.float32), 1)
    return Statistics({EMBODIMENT: stats}, std_floor=1e-2)


def observation(rng: np.random.Generator) -> dict[str, dict[str, np.ndarray]]:
    return {
        "images": {
            "main": rng.integers(0, 256, (480, 1280, 3), dtype=np.uint8),
            "wrist": rng.integers(0, 256, (480, 640, 3), dtype=np.uint8),
        },
        "proprio": {
            "body": rng.normal(size=6) * 0.1,
            "eef": rng.normal(size=12) * 0.1,
            "eef_to_body": rng.normal(size=12) * 0.1,
            "gripper": rng.uniform(0, 1, 2),
        },
    }


def latency_ms(runner: InferencePolicy, obs: dict, runs: int, warmup: int) -> tuple[float, float, float]:
    """Median and p90 wall-clock ms, and median CPU ms of this process, of one ``predict_chunk``."""
    for _ in range(warmup):
        runner.predict_chunk(obs)
    wall, cpu = [], []
    for _ in range(runs):
        start, start_cpu = time.perf_counter(), time.process_time()
        runner.predict_chunk(obs)
        wall.append((time.perf_counter() - start) * 1e3)
        cpu.append((time.process_time() - start_cpu) * 1e3)
    return statistics.median(wall), float(np.percentile(wall, 90)), statistics.median(cpu)


def report(rows: list, counts: dict[str, dict[str, int]], args: argparse.Namespace, load_before: float) -> str:
    cpu = platform.processor() or platform.machine()
    runs, warmup = args.runs, args.warmup
    lines = [
        f"Machine: {cpu}, {os.cpu_count()} logical CPUs, torch {torch.__version__} with {args.threads} thread(s), "
        f"Python {platform.python_version()}, load average {load_before:.1f} before / {os.getloadavg()[0]:.1f} after.",
        f"Command: `.venv/bin/python benchmarks/bench_inference.py --runs {runs} --threads {args.threads}`.",
        f"MXT (paper defaults), {EMBODIMENT}, chunk {CHUNK}, batch 1: `InferencePolicy.predict_chunk` end to end "
        f"(raw 480x1280 + 480x640 uint8 in, resized; physical units out), median and p90 of {runs} calls "
        f"after {warmup} warm-up calls.",
        "",
        "| image size (main + wrist) | backbone norm | precision | channels_last | median ms | p90 ms "
        "| CPU ms | goal ms | reference ms |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for size_name, sizes, norm, precision, channels_last, median, p90, cpu_ms in rows:
        shape = f"{sizes['main'][0]}x{sizes['main'][1]} + {sizes['wrist'][0]}x{sizes['wrist'][1]}"
        lines.append(
            f"| {shape} | {norm} | {precision} | {'on' if channels_last else 'off'} | {median:.1f} | {p90:.1f} "
            f"| {cpu_ms:.1f} | {GOAL_MS[size_name]} | {REFERENCE_MS[size_name]} |"
        )
    parts = sorted({p for c in counts.values() for p in c})
    lines += [
        "",
        f"Parameters per part ({EMBODIMENT}, paper defaults; HPT's `encoder` is its frozen ResNet-18):",
        "",
        "| policy | " + " | ".join(parts) + " | total |",
        "|---" * (len(parts) + 2) + "|",
    ]
    for name, c in counts.items():
        lines.append(f"| {name} | " + " | ".join(f"{c.get(p, 0):,}" for p in parts) + f" | {sum(c.values()):,} |")
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    embodiment = default_registry()[EMBODIMENT]
    obs = observation(np.random.default_rng(0))
    stats = identity_statistics()
    load_before = os.getloadavg()[0]
    rows = []
    for size_name, sizes in SIZES.items():
        for norm, channels_last, precisions in VARIANTS:
            options = {"channels_last": channels_last, "backbone_norm": norm}
            policy = build_policy("mxt", options, embodiments=[embodiment], image_sizes=sizes, chunk_size=CHUNK)
            for precision in precisions:
                runner = InferencePolicy(policy, stats, EMBODIMENT, sizes, bf16=precision == "bf16")
                times = latency_ms(runner, obs, args.runs, args.warmup)
                rows.append((size_name, sizes, norm, precision, channels_last, *times))
    counts = {}
    for name in available_policies():
        policy = build_policy(name, {}, embodiments=[embodiment], image_sizes=SIZES["small"], chunk_size=CHUNK)
        counts[name] = policy.parameter_counts()

    sys.stdout.write(report(rows, counts, args, load_before))
    return 0


if __name__ == "__main__":
    sys.exit(main())
