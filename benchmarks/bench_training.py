"""Training throughput of MXT at the reference size against its encoder-only bound; prints a markdown section.

Reference configuration (issue 3): batch 16, main 120x320, wrist 120x160, chunk 60, LocoMan unimanual,
the paper's MXT sizes. Measured in one run, median of ``--repeats`` timing windows each:

* training samples/s of one full step (forward, backward, the trainer's fused AdamW) on an in-memory batch, in fp32
  and in bf16 autocast + channels_last;
* the bound as issue 3 defines it: the two ResNet-18 encoders alone (MXT's default BatchNorm backbone),
  forward + backward, at the same size and precision (autocast's weight casts included, no optimizer);
* the same bound plus the fused AdamW step over the encoders' own 22.4M parameters, which any training of
  them must also do ("bound + AdamW");
* MXT's forward + backward alone (no optimizer step), the counterpart of the bound: the difference is the
  non-encoder work (tokenizer attention, trunk, detokenizers, loss);
* with ``--compile``, the bf16 training step with ``torch.compile`` applied to everything but the ResNet-18s
  (see :func:`compile_outside_encoders`); its first step (the compile time) is reported;

every round times one window of each variant in turn, so machine load hits them alike. Rates are given
by wall-clock and by this process's CPU time (the latter is robust to other jobs on a shared machine
when ``--threads 1``). The bf16-vs-fp32 accuracy study is ``bench_precision.py``.

Run: ``.venv/bin/python benchmarks/bench_training.py`` (prints a markdown section for RESULTS.md).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable

import torch

from human2locoman.data.representation import learning_dim
from human2locoman.embodiments import get_embodiment
from human2locoman.policy.base import Policy
from human2locoman.policy.layers import ResNet18Features, resnet18_features
from human2locoman.policy.registry import build_policy
from human2locoman.training.optim import adamw
from human2locoman.training.precision import cpu_has_bf16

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


def interleaved_rates(
    steps: dict[str, Callable[[], None]], window: int, repeats: int
) -> dict[str, tuple[list[float], list[float]]]:
    """Wall-clock and CPU-time samples/s of each step function over ``repeats`` rounds; every round times
    one window of ``window`` calls of each function in turn, so slow phases of a shared machine hit all alike."""
    for step in steps.values():
        step()  # warm-up
    rates: dict[str, tuple[list[float], list[float]]] = {name: ([], []) for name in steps}
    for _ in range(repeats):
        for name, step in steps.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            for _ in range(window):
                step()
            rates[name][0].append(window * BATCH / (time.perf_counter() - start))
            rates[name][1].append(window * BATCH / (time.process_time() - start_cpu))
    return rates


def compile_outside_encoders(policy: Policy) -> None:
    """``torch.compile`` the policy's computation except its ResNet-18s, which stay eager (inductor's CPU
    convolutions were slower than oneDNN's), with dropout drawn by eager's RNG (inductor's CPU RNG was
    slower than ``bernoulli_``)."""
    torch._inductor.config.fallback_random = True
    for module in policy.modules():
        if isinstance(module, ResNet18Features):
            module.forward = torch.compiler.disable(module.forward)  # type: ignore[method-assign,unused-ignore]
    policy.compute = torch.compile(policy.compute)  # type: ignore[method-assign,unused-ignore]


def mxt_step(
    bf16: bool, channels_last: bool, optimizer_step: bool = True, compiled: bool = False
) -> Callable[[], None]:
    """One MXT training step on the reference batch; without ``optimizer_step`` forward + backward only."""
    torch.manual_seed(0)
    policy = build_policy(
        "mxt", {"channels_last": channels_last}, embodiments=[get_embodiment(EMBODIMENT)], image_sizes=SIZES,
        chunk_size=CHUNK,
    )  # fmt: skip
    if compiled:
        compile_outside_encoders(policy)
    optimizer = adamw(policy.parameters(), lr=5e-5, weight_decay=1e-4, device=torch.device("cpu"))
    batch = reference_batch()

    def step() -> None:
        optimizer.zero_grad(set_to_none=True)
        with autocast(bf16):
            loss, _ = policy(batch)
        loss.backward()
        if optimizer_step:
            optimizer.step()

    return step


def encoder_step(bf16: bool, channels_last: bool, optimizer_step: bool = False) -> Callable[[], None]:
    """The bound: the two ResNet-18 feature extractors (as MXT builds them), forward + backward; with
    ``optimizer_step`` also the fused AdamW step over their parameters."""
    encoders = {view: resnet18_features() for view in SIZES}
    images = {view: torch.randn(BATCH, 3, *size) for view, size in SIZES.items()}
    if channels_last:
        for view in SIZES:
            encoders[view].to(memory_format=torch.channels_last)
            images[view] = images[view].contiguous(memory_format=torch.channels_last)
    parameters = [p for encoder in encoders.values() for p in encoder.parameters()]
    optimizer = adamw(parameters, lr=5e-5, weight_decay=1e-4, device=torch.device("cpu"))

    def step() -> None:
        optimizer.zero_grad(set_to_none=True)
        for view, encoder in encoders.items():
            with autocast(bf16):
                out = encoder(images[view])
            out.float().mean().backward()
        if optimizer_step:
            optimizer.step()

    return step


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2, help="steps per timing window")
    parser.add_argument("--repeats", type=int, default=5, help="timing rounds (the median is reported)")
    parser.add_argument("--threads", type=int, default=torch.get_num_threads(), help="torch intra-op threads")
    parser.add_argument("--compile", action="store_true", help="also time the bf16 step under torch.compile")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    load_before = os.getloadavg()[0]
    variants = (("fp32", False, False), ("bf16 + channels_last", True, True))
    steps: dict[str, Callable[[], None]] = {}
    for label, bf16, channels_last in variants:
        steps[f"mxt {label}"] = mxt_step(bf16, channels_last)
        steps[f"mxt fwd+bwd {label}"] = mxt_step(bf16, channels_last, optimizer_step=False)
        steps[f"bound {label}"] = encoder_step(bf16, channels_last)
        steps[f"bound + AdamW {label}"] = encoder_step(bf16, channels_last, optimizer_step=True)
    compile_seconds = None
    if args.compile:
        compiled = steps["mxt compiled bf16 + channels_last"] = mxt_step(True, True, compiled=True)
        start = time.perf_counter()
        compiled()
        compile_seconds = time.perf_counter() - start
    rates = interleaved_rates(steps, args.steps, args.repeats)

    out = sys.stdout.write
    out("## Training\n\n")
    out(f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPU cores (shared), ")
    out(f"torch {torch.__version__}, {args.threads} thread(s), native CPU bf16: {cpu_has_bf16()}, ")
    out(f"load average {load_before:.1f} before / {os.getloadavg()[0]:.1f} after (other jobs share the cores).\n")
    out(f"Command: `.venv/bin/python benchmarks/bench_training.py --steps {args.steps} --repeats {args.repeats} ")
    out(f"--threads {args.threads}{' --compile' if args.compile else ''}`.\n\n")
    out(f"MXT (paper sizes), {EMBODIMENT}, batch {BATCH}, main 120x320, wrist 120x160, chunk {CHUNK}; ")
    out(f"{args.repeats} rounds, each timing {args.steps} steps of every variant in turn ")
    out("(one in-memory batch, no data loading). samples/s: median of rounds by wall clock, and by CPU time; ")
    out("`this / bound`: median over rounds of this step's rate over the bound's (the goal: mxt >= 85%).")
    if compile_seconds is not None:
        out(f" The compiled step's first call (compilation; inductor caches it on disk) took {compile_seconds:.0f} s.")
    out("\n\n| precision | step | samples/s wall | samples/s CPU | this / bound (wall; CPU) | runs (wall) |\n")
    out("|---|---|---|---|---|---|\n")
    for name, (wall, cpu) in rates.items():
        label = next(label for label, _, _ in variants if name.endswith(label))
        bound_wall, bound_cpu = rates[f"bound {label}"]
        ratio_wall = statistics.median(t / b for t, b in zip(wall, bound_wall, strict=True))
        ratio_cpu = statistics.median(t / b for t, b in zip(cpu, bound_cpu, strict=True))
        runs = ", ".join(f"{r:.1f}" for r in wall)
        out(f"| {label} | {name.removesuffix(' ' + label)} | {statistics.median(wall):.1f} | ")
        out(f"{statistics.median(cpu):.1f} | {ratio_wall:.0%}; {ratio_cpu:.0%} | {runs} |\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
