"""bf16 vs fp32 accuracy: validation loss of otherwise identical training runs; prints a markdown section.

Same data (scripted toy-collection demonstrations on LocoMan, collected once into ``--data`` if it holds no
episodes), same preset, seed and batches; only ``precision`` differs. Every seed gives one fp32 and one
bf16 run, so the fp32-vs-bf16 gap can be read against the seed-to-seed spread. Reported: the validation
loss at the end, the mean over the last ``--tail`` validations (less sensitive to one noisy evaluation),
and the best.

    .venv/bin/python benchmarks/bench_precision.py --data /tmp/toy --steps 400 --seeds 0 1 2
"""

from __future__ import annotations

import argparse
import logging
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import torch

from human2locoman.data.episode import list_episodes
from human2locoman.training.precision import cpu_has_bf16
from human2locoman.training.presets import load_preset
from human2locoman.training.trainer import Trainer

PRECISIONS = ("fp32", "bf16")
log = logging.getLogger("bench_precision")


def collect(data: Path, episodes: int) -> None:
    """Scripted toy-collection demonstrations on LocoMan (unimanual right) into ``data``, unless already there."""
    if data.is_dir() and len(list_episodes(data)) >= episodes:
        return
    command = ["h2l", "collect", "scripted", "--task", "toy_collection", "--embodiment", "locoman"]
    command += ["--episodes", str(episodes), "--out", str(data), "--no-progress"]
    subprocess.run(command, check=True, env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")})


def run(args: argparse.Namespace, out: Path, precision: str, seed: int) -> dict[int, float]:
    """Validation losses by step of one run."""
    overrides = [*args.set, f"precision={precision}", f"seed={seed}", f"steps={args.steps}"]
    overrides += [f"eval_every={args.eval_every}", f"checkpoint_every={args.steps}", "device=cpu"]
    config = load_preset(args.preset, overrides)
    start = time.perf_counter()
    result = Trainer(config, [args.data], out, progress=False).fit()
    log.info("%s seed %d: %.0f s, val %s", precision, seed, time.perf_counter() - start, result.val_losses)
    return result.val_losses


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="episode folder (collected here when empty)")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--preset", default="mxt-scratch-quick")
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--eval-every", type=int, default=50)
    parser.add_argument("--tail", type=int, default=3, help="validations averaged at the end")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads (1: robust on a loaded machine)")
    parser.add_argument("--set", nargs="*", default=[], help="preset overrides key=value (as h2l train --set)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stderr)
    torch.set_num_threads(args.threads)
    collect(args.data, args.episodes)
    load_before = os.getloadavg()[0]
    losses: dict[tuple[str, int], dict[int, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in args.seeds:
            for precision in PRECISIONS:
                out = Path(tmp) / f"{precision}-{seed}"
                losses[precision, seed] = run(args, out, precision, seed)

    def summary(values: dict[int, float]) -> tuple[float, float, float]:
        ordered = [values[s] for s in sorted(values)]
        return ordered[-1], statistics.mean(ordered[-args.tail :]), min(ordered)

    out = sys.stdout.write
    out(f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPU cores (shared), ")
    out(f"torch {torch.__version__}, {args.threads} thread(s), native CPU bf16: {cpu_has_bf16()}, ")
    out(f"load average {load_before:.1f} before / {os.getloadavg()[0]:.1f} after.\n")
    seeds = " ".join(str(s) for s in args.seeds)
    sets = f" --set {' '.join(args.set)}" if args.set else ""
    out(f"Command: `.venv/bin/python benchmarks/bench_precision.py --data DIR --preset {args.preset} ")
    out(f"--steps {args.steps} ")
    out(f"--eval-every {args.eval_every} --seeds {seeds}{sets}`.\n")
    out(f"Preset `{args.preset}` ({args.steps} steps, validation every {args.eval_every} on its fixed subset), ")
    out(f"{args.episodes} scripted toy-collection episodes (LocoMan unimanual right); per seed one fp32 and one ")
    out("bf16 run, identical but for `precision` (bf16 validates under autocast too).\n\n")
    out(f"| seed | fp32 val loss: last / mean of last {args.tail} / best | bf16: last / mean / best ")
    out(f"| bf16 vs fp32 (mean of last {args.tail}) |\n|---|---|---|---|\n")
    gaps = []
    for seed in args.seeds:
        fp32, bf16 = summary(losses["fp32", seed]), summary(losses["bf16", seed])
        gaps.append(bf16[1] / fp32[1] - 1)
        out(f"| {seed} | {fp32[0]:.4f} / {fp32[1]:.4f} / {fp32[2]:.4f} | {bf16[0]:.4f} / {bf16[1]:.4f} / ")
        out(f"{bf16[2]:.4f} | {gaps[-1]:+.2%} |\n")
    tails = {p: [summary(losses[p, s])[1] for s in args.seeds] for p in PRECISIONS}
    means = {p: statistics.mean(v) for p, v in tails.items()}
    spread = (max(tails["fp32"]) - min(tails["fp32"])) / means["fp32"] if len(args.seeds) > 1 else float("nan")
    out(f"\nOver seeds: fp32 {means['fp32']:.4f}, bf16 {means['bf16']:.4f}, bf16 vs fp32 ")
    out(f"{means['bf16'] / means['fp32'] - 1:+.2%} (per seed {', '.join(f'{g:+.2%}' for g in gaps)}); ")
    out(f"fp32 seed-to-seed spread (max - min) / mean: {spread:.2%}.\n")
    out("\nValidation loss by step (fp32 | bf16):\n\n| step | " + " | ".join(f"seed {s}" for s in args.seeds))
    out(" |\n|---" + "|---" * len(args.seeds) + "|\n")
    for step in sorted(losses["fp32", args.seeds[0]]):
        cells = [f"{losses['fp32', s][step]:.4f} \\| {losses['bf16', s][step]:.4f}" for s in args.seeds]
        out(f"| {step} | " + " | ".join(cells) + " |\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
