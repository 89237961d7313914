"""Data loader throughput: decoded-frame cache vs JPEG decoding per sample (issue 2, item 7).

Writes LocoMan unimanual synthetic episodes JPEG-compressed at the official size (main 480x1280,
wrist 480x640), then measures training samples/s of ``build_loaders`` at 120x320 main + 120x160 wrist
(chunk 60, batch 16, 2 workers) with ``cache: auto`` and ``cache: off``, median of several runs, and
prints a markdown section for ``benchmarks/RESULTS.md``.

    .venv/bin/python benchmarks/bench_loader.py [--episodes 4 --length 100 --batches 40 --runs 3]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import torch
from torch.utils.data import DataLoader

from human2locoman.data.dataset import DataConfig
from human2locoman.data.loader import build_loaders
from human2locoman.data.synthetic import write_dataset

EMBODIMENT = "locoman_unimanual_right"
OFFICIAL_SIZE = (480, 1280)


def samples_per_second(loader: DataLoader, batches: int) -> float:
    """Samples/s over ``batches`` batches, after one warm-up batch (worker start-up is not counted)."""
    iterator = iter(loader)
    next(iterator)
    count, start = 0, time.perf_counter()
    for _ in range(batches):
        batch = next(iterator)
        count += sum(len(tensors["frame"]) for tensors in batch.values())
    return count / (time.perf_counter() - start)


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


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
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp) / "locoman"
        write_dataset(directory, EMBODIMENT, args.episodes, args.length, image_size=OFFICIAL_SIZE, compress=True)
        results: dict[str, list[float]] = {}
        setup: dict[str, float] = {}
        for mode, batches in (("auto", args.batches), ("off", args.decode_batches)):
            config = DataConfig(chunk_size=60, val_fraction=0.0, cache=mode)
            start = time.perf_counter()
            loaders = build_loaders([directory], config, args.batch_size, args.workers, seed=0, progress=False)
            setup[mode] = time.perf_counter() - start
            results[mode] = [samples_per_second(loaders.train, batches) for _ in range(args.runs)]
            del loaders
    cached, decoded = (statistics.median(results[m]) for m in ("auto", "off"))
    frames = args.episodes * args.length
    lines = [
        "## Data loader",
        "",
        f"Machine: {cpu_name()}, {torch.get_num_threads()} torch thread, {platform.python_version()} Python, "
        f"torch {torch.__version__}; shared with other jobs, so figures vary between runs.",
        f"Command: `{' '.join(['.venv/bin/python', 'benchmarks/bench_loader.py', *(argv or sys.argv[1:])])}`",
        "",
        f"{args.episodes} LocoMan unimanual episodes x {args.length} frames, JPEG at 480x1280 (main) / 480x640 "
        f"(wrist); loader at 120x320 + 120x160, chunk 60, batch {args.batch_size}, {args.workers} workers; "
        f"median of {args.runs} runs.",
        "",
        "| frames | samples/s (median) | runs | setup (s) |",
        "|---|---|---|---|",
        f"| cached (`cache: auto`) | {cached:.0f} | {', '.join(f'{v:.0f}' for v in results['auto'])} | "
        f"{setup['auto']:.1f} (cache build of {frames} frames x 2 views) |",
        f"| decoded per sample (`cache: off`) | {decoded:.0f} | {', '.join(f'{v:.0f}' for v in results['off'])} | "
        f"{setup['off']:.1f} |",
        "",
        f"Cached / decoded: {cached / decoded:.1f}x. Goal: cached >= 500 samples/s "
        f"({'met' if cached >= 500 else 'not met'} in this run).",
    ]
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
