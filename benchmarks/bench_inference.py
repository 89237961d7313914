"""Inference latency of one action chunk and parameter counts per part; prints a markdown section.

MXT (paper defaults: BatchNorm backbones, eval mode), LocoMan unimanual-right, chunk 60, batch 1, end to
end (uint8 frames in, preprocessing, physical units out), at the small training size (main 120x320 +
wrist 120x160) and at the full size (480x1280 + 480x640). Small-size frames arrive either at the model's
size (as the simulation renders them: no resize) or raw at 480x1280 / 480x640 (resized). Two paths:

* ``InferencePolicy.predict_chunk``: its inference copy (BatchNorm folded, channels_last; bf16 = the
  ResNet-18s in bfloat16, the rest fp32);
* ``eager``: the same preprocessing, then the trained policy itself in eval mode (channels_last on, bf16 =
  autocast over the whole model), as ``predict_chunk`` ran before the inference copy.

Every round times one call of every variant in turn (so machine load hits all alike); median and p90 of
``--runs`` rounds after ``--warmup`` rounds.

    .venv/bin/python benchmarks/bench_inference.py --runs 20
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from _common import identity_statistics

from human2locoman.embodiments import default_registry
from human2locoman.policy.base import Policy
from human2locoman.policy.inference import InferencePolicy, Observation
from human2locoman.policy.registry import available_policies, build_policy

EMBODIMENT = "locoman_unimanual_right"
CHUNK = 60
RAW = {"main": (480, 1280), "wrist": (480, 640)}
SIZES = {"small": {"main": (120, 320), "wrist": (120, 160)}, "full": RAW}
REFERENCE_MS = {"small": 86, "full": 658}
GOAL_MS = {"small": 30, "full": 300}


@dataclass
class Variant:
    size: str
    frames: str
    path: str
    precision: str
    call: Callable[[], object]


def observation(rng: np.random.Generator, sizes: dict[str, tuple[int, int]]) -> dict[str, dict[str, np.ndarray]]:
    return {
        "images": {view: rng.integers(0, 256, (*size, 3), dtype=np.uint8) for view, size in sizes.items()},
        "proprio": {
            "body": rng.normal(size=6) * 0.1,
            "eef": rng.normal(size=12) * 0.1,
            "eef_to_body": rng.normal(size=12) * 0.1,
            "gripper": rng.uniform(0, 1, 2),
        },
    }


def eager_chunk(runner: InferencePolicy, policy: Policy, obs: Observation, bf16: bool) -> dict[str, np.ndarray]:
    """``predict_chunk`` with the trained policy itself (eval mode, autocast when bf16) instead of the copy."""
    batch = runner.preprocess(obs)
    bf16_autocast = torch.autocast("cpu", dtype=torch.bfloat16) if bf16 else contextlib.nullcontext()
    with torch.inference_mode(), bf16_autocast:
        predictions = policy.predict(EMBODIMENT, batch)
    return {m: runner.postprocess(m, p[0].float().numpy()) for m, p in predictions.items()}


def variants(rng: np.random.Generator, size_names: list[str]) -> list[Variant]:
    embodiment = default_registry()[EMBODIMENT]
    stats = identity_statistics(EMBODIMENT)
    raw = observation(rng, RAW)
    out = []
    for size in size_names:
        sizes = SIZES[size]
        torch.manual_seed(0)
        policy = build_policy(
            "mxt", {"channels_last": True}, embodiments=[embodiment], image_sizes=sizes, chunk_size=CHUNK
        ).eval()
        frames = {"raw 480x1280 resized": raw}
        if size == "small":
            frames = {"at model size": {**raw, "images": observation(rng, sizes)["images"]}, **frames}
        for precision in ("fp32", "bf16"):
            bf16 = precision == "bf16"
            runner = InferencePolicy(policy, stats, EMBODIMENT, sizes, bf16=bf16)
            for frame_name, obs in frames.items():
                eager = functools.partial(eager_chunk, runner, policy, obs, bf16)
                out.append(Variant(size, frame_name, "eager", precision, eager))
                out.append(
                    Variant(size, frame_name, "predict_chunk", precision, functools.partial(runner.predict_chunk, obs))
                )
    return out


def latencies(runs: list[Variant], rounds: int, warmup: int) -> list[tuple[float, float, float]]:
    """Per variant: median and p90 wall-clock ms, median CPU ms of this process; rounds interleave variants."""
    wall: list[list[float]] = [[] for _ in runs]
    cpu: list[list[float]] = [[] for _ in runs]
    for round_index in range(warmup + rounds):
        for i, variant in enumerate(runs):
            start, start_cpu = time.perf_counter(), time.process_time()
            variant.call()
            if round_index >= warmup:
                wall[i].append((time.perf_counter() - start) * 1e3)
                cpu[i].append((time.process_time() - start_cpu) * 1e3)
    return [
        (statistics.median(w), float(np.percentile(w, 90)), statistics.median(c))
        for w, c in zip(wall, cpu, strict=True)
    ]


def report(runs: list[Variant], times: list, counts: dict, args: argparse.Namespace, load_before: float) -> str:
    cpu = platform.processor() or platform.machine()
    lines = [
        f"Machine: {cpu}, {os.cpu_count()} logical CPUs, torch {torch.__version__} with {args.threads} thread(s), "
        f"Python {platform.python_version()}, load average {load_before:.1f} before / {os.getloadavg()[0]:.1f} after.",
        f"Command: `.venv/bin/python benchmarks/bench_inference.py --runs {args.runs} --threads {args.threads} "
        f"--sizes {' '.join(args.sizes)}`.",
        f"MXT (paper defaults, BatchNorm backbones), {EMBODIMENT}, chunk {CHUNK}, batch 1, end to end; "
        f"median and p90 of {args.runs} interleaved rounds after {args.warmup} warm-up rounds. `eager` = the "
        "trained policy itself (channels_last, bf16 autocast); `predict_chunk` = its inference copy "
        "(BatchNorm folded, channels_last, bf16 = ResNet-18s in bf16).",
        "",
        "| model size (main + wrist) | frames | path | precision | median ms | p90 ms | CPU ms | goal ms "
        "| reference ms |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for v, (median, p90, cpu_ms) in zip(runs, times, strict=True):
        sizes = SIZES[v.size]
        shape = f"{sizes['main'][0]}x{sizes['main'][1]} + {sizes['wrist'][0]}x{sizes['wrist'][1]}"
        lines.append(
            f"| {shape} | {v.frames} | {v.path} | {v.precision} | {median:.1f} | {p90:.1f} | {cpu_ms:.1f} "
            f"| {GOAL_MS[v.size]} | {REFERENCE_MS[v.size]} |"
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
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    parser.add_argument("--sizes", nargs="+", choices=list(SIZES), default=list(SIZES), help="model image sizes")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    load_before = os.getloadavg()[0]
    runs = variants(np.random.default_rng(0), args.sizes)
    times = latencies(runs, args.runs, args.warmup)
    embodiment = default_registry()[EMBODIMENT]
    counts = {}
    for name in available_policies():
        policy = build_policy(name, {}, embodiments=[embodiment], image_sizes=SIZES["small"], chunk_size=CHUNK)
        counts[name] = policy.parameter_counts()
    sys.stdout.write(report(runs, times, counts, args, load_before))
    return 0


if __name__ == "__main__":
    sys.exit(main())
