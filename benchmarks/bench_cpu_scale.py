"""Training throughput of MXT at the CPU scale (``mxt-scratch-quick``) against the paper's scale at the same
images (the quick images on the task preset's model), and of HIT at the CPU scale (``hit-quick``) with and
without its pooled image tokens (``token_grid``), in one run.

One optimizer step (forward, backward, AdamW) on a synthetic batch of LocoMan unimanual-right samples in the
dataset's format; the median of ``--repeats`` steps after two warm-up steps, the two scales interleaved.
Data loading is not included (it runs in a DataLoader worker beside the step). Run::

    .venv/bin/python benchmarks/bench_cpu_scale.py [--threads 2] [--repeats 10]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable

import torch
from _common import machine

from human2locoman.embodiments import default_registry
from human2locoman.policy.registry import build_policy
from human2locoman.training.optim import adamw
from human2locoman.training.presets import load_preset

EMBODIMENT = "locoman_unimanual_right"
SCALES = {
    "CPU scale (mxt-scratch-quick)": ("mxt-scratch-quick", []),
    "paper scale at the same images": (
        "mxt-scratch-toy_collection",
        ["batch_size=32", "data.chunk_size=60", "data.image_sizes.main=[60,160]", "data.image_sizes.wrist=[60,80]"],
    ),
    "HIT, CPU scale (hit-quick, 8 tokens per view)": ("hit-quick", []),
    "HIT, CPU scale, a token per feature-map position": ("hit-quick", ["model.config.token_grid=null"]),
}


def step_timer(preset: str, overrides: list[str]) -> tuple[Callable[[], float], int, int]:
    """A function that runs one training step and returns its seconds; the batch size; the parameter count."""
    config = load_preset(preset, [*overrides, "batch_size=32"])
    embodiment = default_registry()[EMBODIMENT]
    sizes, chunk = config.data.image_sizes, config.data.chunk_size
    policy = build_policy(
        config.model.name, config.model.config, embodiments=[embodiment], image_sizes=sizes, chunk_size=chunk
    )
    batch_size = config.batch_size
    generator = torch.Generator().manual_seed(0)
    sample: dict[str, torch.Tensor] = {f"obs.{v}": torch.randn(batch_size, 3, *sizes[v], generator=generator)
                                       for v in embodiment.images}  # fmt: skip
    if config.data.future_images:
        for v in embodiment.images:
            sample[f"future.{v}"] = torch.randn(batch_size, 3, *sizes[v], generator=generator)
    for name, dim in policy.learning_dims("proprio").items():
        sample[f"obs.{name}"] = torch.randn(batch_size, dim, generator=generator)
    for name, dim in policy.learning_dims("actions").items():
        sample[f"action.{name}"] = torch.randn(batch_size, chunk, dim, generator=generator)
    sample["is_pad"] = torch.zeros(batch_size, chunk, dtype=torch.bool)
    optimizer = adamw(policy.parameters(), 1e-4, 1e-4, torch.device("cpu"))
    batch = {EMBODIMENT: sample}

    def step() -> float:
        start = time.perf_counter()
        optimizer.zero_grad(set_to_none=True)
        loss, _ = policy(batch)
        loss.backward()
        optimizer.step()
        return time.perf_counter() - start

    return step, batch_size, sum(p.numel() for p in policy.parameters())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    timers = {label: step_timer(*spec) for label, spec in SCALES.items()}
    times: dict[str, list[float]] = {label: [] for label in timers}
    for step, _, _ in timers.values():
        step()
        step()
    for _ in range(args.repeats):
        for label, (step, _, _) in timers.items():
            times[label].append(step())
    out = sys.stdout.write
    out(f"Machine: {machine()}; torch {torch.__version__}, {args.threads} thread(s), fp32, batch 32\n")
    out("| scale | parameters | step (median) | samples/s |\n|---|---|---|---|\n")
    for label, (_, batch_size, parameters) in timers.items():
        median = statistics.median(times[label])
        out(f"| {label} | {parameters / 1e6:.2f}M | {1000 * median:.0f} ms | {batch_size / median:.0f} |\n")


if __name__ == "__main__":
    main()
