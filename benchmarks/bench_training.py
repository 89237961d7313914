"""Training throughput of MXT at the reference size, its encoder-only bound, and bf16-vs-fp32 accuracy.

Reference configuration (issue 3): batch 16, main 120x320, wrist 120x160, chunk 60, LocoMan unimanual,
the paper's MXT sizes. Measured in one run, median of ``--repeats`` timing windows each:

* training samples/s of one full step (forward, backward, fused AdamW) on an in-memory batch, in fp32
  and in bf16 autocast + channels_last;
* the bound: the two ResNet-18 encoders alone (MXT's default BatchNorm backbone), forward + backward, at
  the same size and precision; timing windows of all four alternate so machine load hits them alike;
* the validation loss of two otherwise identical trainer runs (tiny MXT, synthetic episodes), fp32 vs bf16.

Run: ``.venv/bin/python benchmarks/bench_training.py`` (prints a markdown section for RESULTS.md).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import torch

from human2locoman.data.representation import learning_dim
from human2locoman.data.synthetic import write_dataset
from human2locoman.embodiments import get_embodiment
from human2locoman.policy.layers import resnet18_features
from human2locoman.policy.registry import build_policy
from human2locoman.training.precision import cpu_has_bf16
from human2locoman.training.presets import load_preset
from human2locoman.training.trainer import Trainer

EMBODIMENT = "locoman_unimanual_right"
SIZES = {"main": (120, 320), "wrist": (120, 160)}
BATCH, CHUNK = 16, 60


def reference_batch() -> dict[str, dict[str, torch.Tensor]]:
    """A random batch ``{embodiment: {key: (16, ...)}}`` in the dataset's sample format."""
    e = get_embodiment(EMBODIMENT)
    sample: dict[str, torch.Tensor] = {f"obs.{v}": torch.randn(BATCH, 3, *SIZES[v]) for v in e.images}
    for layout in e.modalities.proprio:
        sample[f"obs.{layout.name}"] = torch.randn(BATCH, learning_dim(layout))
    for layout in e.modalities.actions:
        sample[f"action.{layout.name}"] = torch.randn(BATCH, CHUNK, learning_dim(layout))
    sample["is_pad"] = torch.zeros(BATCH, CHUNK, dtype=torch.bool)
    return {EMBODIMENT: sample}


def autocast(bf16: bool) -> contextlib.AbstractContextManager[None]:
    return torch.autocast("cpu", dtype=torch.bfloat16) if bf16 else contextlib.nullcontext()


def interleaved_rates(steps: dict[str, Callable[[], None]], window: int, repeats: int) -> dict[str, list[float]]:
    """Samples/s of each step function over ``repeats`` rounds; every round times one window of ``window``
    calls of each function in turn, so slow phases of a shared machine hit all of them alike."""
    for step in steps.values():
        step()  # warm-up
    rates: dict[str, list[float]] = {name: [] for name in steps}
    for _ in range(repeats):
        for name, step in steps.items():
            start = time.perf_counter()
            for _ in range(window):
                step()
            rates[name].append(window * BATCH / (time.perf_counter() - start))
    return rates


def mxt_step(bf16: bool, channels_last: bool) -> Callable[[], None]:
    torch.manual_seed(0)
    policy = build_policy(
        "mxt", {"channels_last": channels_last}, embodiments=[get_embodiment(EMBODIMENT)], image_sizes=SIZES,
        chunk_size=CHUNK,
    )  # fmt: skip
    optimizer = torch.optim.AdamW(policy.parameters(), lr=5e-5, weight_decay=1e-4, fused=True)
    batch = reference_batch()

    def step() -> None:
        optimizer.zero_grad(set_to_none=True)
        with autocast(bf16):
            loss, _ = policy(batch)
        loss.backward()
        optimizer.step()

    return step


def encoder_step(bf16: bool, channels_last: bool) -> Callable[[], None]:
    """The bound: the two ResNet-18 feature extractors (as MXT builds them), forward + backward."""
    encoders = {view: resnet18_features() for view in SIZES}
    images = {view: torch.randn(BATCH, 3, *size) for view, size in SIZES.items()}
    if channels_last:
        for view in SIZES:
            encoders[view].to(memory_format=torch.channels_last)
            images[view] = images[view].contiguous(memory_format=torch.channels_last)

    def step() -> None:
        for view, encoder in encoders.items():
            encoder.zero_grad(set_to_none=True)
            with autocast(bf16):
                out = encoder(images[view])
            out.float().mean().backward()

    return step


def validation_losses(steps: int) -> dict[str, float]:
    """Final validation loss of the same tiny-MXT run in fp32 and in bf16 (same data, seed, steps)."""
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        write_dataset(root / "robot", EMBODIMENT, 6, 24, image_size=(32, 64), seed=0)
        out = {}
        for precision in ("fp32", "bf16"):
            overrides = [f"steps={steps}", f"eval_every={steps}", f"checkpoint_every={steps}", f"precision={precision}"]
            overrides += ["eval_batches=8", "batch_size=8", "device=cpu", "optimizer.lr=1e-3", "data.val_fraction=0.34"]
            config = load_preset("mxt-scratch-smoke", overrides)
            result = Trainer(config, [root / "robot"], root / precision, progress=False).fit()
            out[precision] = result.val_losses[steps]
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2, help="steps per timing window")
    parser.add_argument("--repeats", type=int, default=5, help="timing rounds (the median is reported)")
    parser.add_argument("--val-steps", type=int, default=60, help="training steps of the accuracy comparison")
    args = parser.parse_args()
    variants = (("fp32", False, False), ("bf16 + channels_last", True, True))
    steps: dict[str, Callable[[], None]] = {}
    for label, bf16, channels_last in variants:
        steps[f"mxt {label}"] = mxt_step(bf16, channels_last)
        steps[f"bound {label}"] = encoder_step(bf16, channels_last)
    rates = interleaved_rates(steps, args.steps, args.repeats)
    losses = validation_losses(args.val_steps)
    gap = (losses["bf16"] - losses["fp32"]) / losses["fp32"]

    out = sys.stdout.write
    out("## Training\n\n")
    out(f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPU cores (shared), ")
    out(f"torch {torch.__version__}, {torch.get_num_threads()} threads, native CPU bf16: {cpu_has_bf16()}, ")
    out(f"load average at the end {os.getloadavg()[0]:.1f} (other jobs share the cores).\n")
    out(f"Command: `.venv/bin/python benchmarks/bench_training.py --steps {args.steps} --repeats {args.repeats}`.\n\n")
    out(f"MXT (paper sizes), {EMBODIMENT}, batch {BATCH}, main 120x320, wrist 120x160, chunk {CHUNK}; ")
    out(f"{args.repeats} rounds, each timing {args.steps} steps of every variant in turn ")
    out("(one in-memory batch, no data loading).\n\n")
    out("| precision | MXT train samples/s: median (best) | bound: 2x ResNet-18 fwd+bwd: median (best) | ")
    out("MXT / bound (median of rounds) | runs MXT; bound |\n|---|---|---|---|---|\n")
    for label, _, _ in variants:
        train, bound = rates[f"mxt {label}"], rates[f"bound {label}"]
        ratio = statistics.median(t / b for t, b in zip(train, bound, strict=True))
        runs = ", ".join(f"{r:.1f}" for r in train) + "; " + ", ".join(f"{r:.1f}" for r in bound)
        out(f"| {label} | {statistics.median(train):.1f} ({max(train):.1f}) | ")
        out(f"{statistics.median(bound):.1f} ({max(bound):.1f}) | {ratio:.0%} | {runs} |\n")
    out(f"\nbf16 vs fp32 accuracy (tiny MXT, synthetic episodes, {args.val_steps} steps, same seed and batches): ")
    out(f"validation loss fp32 {losses['fp32']:.4f}, bf16 {losses['bf16']:.4f}, relative difference {gap:+.2%}.\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
