"""Data loader throughput: decoded-frame cache vs JPEG decoding per sample (issue 2, item 7).

Writes LocoMan unimanual synthetic episodes JPEG-compressed at the official size (main 480x1280,
wrist 480x640), then measures training samples/s of ``build_loaders`` at 120x320 main + 120x160 wrist
(chunk 60, batch 16, 2 workers) with ``cache: auto`` and ``cache: off``, median of several runs, and
prints a markdown section for ``benchmarks/RESULTS.md``.

    .venv/bin/python benchmarks/bench_loader.py [--episodes 4 --length 100 --batches 40 --runs 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import torch
from _common import cpu_name
from torch.utils.data import DataLoader

from human2locoman.data.dataset import DataConfig
from human2locoman.data.loader import build_loaders
from human2locoman.data.sampler import Batch
from human2locoman.data.synthetic import write_dataset

EMBODIMENT = "locoman_unimanual_right"
OFFICIAL_SIZE = (480, 1280)


def endless(loader: DataLoader) -> Iterator[Batch]:
    """Batches across epochs, as a step-based trainer draws them."""
    while True:
        yield from loader


def samples_per_second(loader: DataLoader, batches: int, clock: Callable[[], float]) -> float:
    """Samples per second of ``clock`` over ``batches`` batches, after one warm-up batch (worker start-up)."""
    iterator = endless(loader)
    next(iterator)
    count, start = 0, clock()
    for _ in range(batches):
        batch = next(iterator)
        count += sum(len(tensors["frame"]) for tensors in batch.values())
    return count / (clock() - start)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--length", type=int, default=100, help="frames per episode")
    parser.add_argument("--batches", type=int, default=40, help="timed batches per run (cached)")
    parser.add_argument("--decode-batches", type=int, default=10, help="timed batches per run (decoding)")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--batch-size", type=int, default=16)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    load_before = os.getloadavg()[0]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp) / "locoman"
        write_dataset(directory, EMBODIMENT, args.episodes, args.length, image_size=OFFICIAL_SIZE, compress=True)
        for mode, label, batches in (
            ("auto", "cached (`cache: auto`)", args.batches),
            ("off", "decoded per sample (`cache: off`)", args.decode_batches),
        ):
            config = DataConfig(chunk_size=60, val_fraction=0.0, cache=mode)
            for workers, clock, unit in (
                (args.workers, time.perf_counter, f"samples/s, {args.workers} workers"),
                (0, time.process_time, "samples per CPU-second, in-process"),
            ):
                start = time.perf_counter()
                loaders = build_loaders([directory], config, args.batch_size, workers, seed=0, progress=False)
                setup = time.perf_counter() - start
                runs = [samples_per_second(loaders.train, batches, clock) for _ in range(args.runs)]
                rows.append((label, unit, statistics.median(runs), runs, setup))
                del loaders
    median = {(label, unit): value for label, unit, value, _, _ in rows}
    unit = f"samples/s, {args.workers} workers"
    cached, decoded = median["cached (`cache: auto`)", unit], median["decoded per sample (`cache: off`)", unit]
    lines = [
        "## Data loader",
        "",
        f"Machine: {cpu_name()}, {os.cpu_count()} cores shared with other jobs (load average {load_before:.1f} at "
        f"start, {os.getloadavg()[0]:.1f} at end), Python {platform.python_version()}, torch {torch.__version__}.",
        f"Command: `{' '.join(['.venv/bin/python', 'benchmarks/bench_loader.py', *(argv or sys.argv[1:])])}`",
        "",
        f"{args.episodes} LocoMan unimanual episodes x {args.length} frames, JPEG at 480x1280 (main) / 480x640 "
        f"(wrist); loader at 120x320 + 120x160, chunk 60, batch {args.batch_size}; median of {args.runs} runs. "
        "Wall-clock figures depend on the load; samples per CPU-second (one process, no workers) measure the cost.",
        "",
        "| frames | measure | median | runs | setup (s) |",
        "|---|---|---|---|---|",
        *(
            f"| {label} | {unit} | {value:.0f} | {', '.join(f'{v:.0f}' for v in runs)} | {setup:.1f} |"
            for label, unit, value, runs, setup in rows
        ),
        "",
        f"Cached / decoded with {args.workers} workers: {cached / decoded:.1f}x. Setup of the first cached row "
        f"includes building the cache ({args.episodes * args.length} frames x 2 views). Goal: cached >= 500 samples/s "
        f"with {args.workers} workers ({'met' if cached >= 500 else 'not met'} in this run).",
    ]
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
