"""Episode file I/O at the official resolution: JPEG (``compress``) vs raw frames.

Makes one synthetic LocoMan unimanual episode with main 480x1280 and wrist 480x640 frames, then
measures, median of several runs: ``write_episode`` (atomic, fsync included), ``read_episode`` (all
frames decoded), random single-frame reads through ``EpisodeFile.image`` and ``check_episode`` (every
JPEG decoded); and the file size. Prints a markdown section for ``benchmarks/RESULTS.md``.

    .venv/bin/python benchmarks/bench_episode_io.py [--length 60 --runs 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from _common import cpu_name

from human2locoman.data.episode import EpisodeFile, read_episode, write_episode
from human2locoman.data.synthetic import make_episode
from human2locoman.data.validate import check_episode

EMBODIMENT = "locoman_unimanual_right"
OFFICIAL_SIZE = (480, 1280)
RANDOM_READS = 60


def median_seconds(action: Callable[[], object], runs: int) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        action()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def random_reads(path: Path, length: int) -> None:
    order = np.random.default_rng(0).integers(0, length, RANDOM_READS)
    with EpisodeFile(path) as ef:
        for t in order:
            ef.image("main", int(t))
            ef.image("wrist", int(t))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--length", type=int, default=60, help="frames in the episode (60 = 1 s at 60 Hz)")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args(argv)
    episode = make_episode(EMBODIMENT, args.length, image_size=OFFICIAL_SIZE, seed=0)
    frames = args.length
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, compress in (("JPEG (compress)", True), ("raw", False)):
            path = Path(tmp) / f"episode_{int(compress)}.hdf5"
            write_s = median_seconds(lambda p=path, c=compress: write_episode(p, episode, compress=c), args.runs)
            read_s = median_seconds(lambda p=path: read_episode(p), args.runs)
            random_s = median_seconds(lambda p=path: random_reads(p, frames), args.runs)
            check_s = median_seconds(lambda p=path: check_episode(p), args.runs)
            size_mb = path.stat().st_size / 1e6
            rows.append(
                f"| {label} | {frames / write_s:.0f} | {frames / read_s:.0f} | {RANDOM_READS / random_s:.0f} "
                f"| {frames / check_s:.0f} | {size_mb:.1f} |"
            )
    out = [
        "## episode_io",
        "",
        f"Machine: {cpu_name()}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}.",
        f"Command: `.venv/bin/python benchmarks/bench_episode_io.py --length {args.length} --runs {args.runs}`.",
        f"One {EMBODIMENT} episode of {frames} frames, main 480x1280 + wrist 480x640; median of {args.runs} runs;",
        "rates are frames/s (a frame = main + wrist image plus its vectors); random reads are single frames.",
        "",
        "| storage | write | read all | random frame reads | check | file MB |",
        "|---|---|---|---|---|---|",
        *rows,
        "",
    ]
    sys.stdout.write("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
