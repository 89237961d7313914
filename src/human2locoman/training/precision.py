"""Device choice and bf16 autocast, resolved once from the config, both switchable.

channels_last is an option of the policies' image encoders (``PolicyConfig.channels_last``); the trainer
sets it from ``TrainConfig.channels_last``.
"""

from __future__ import annotations

import contextlib
import functools
import logging
from dataclasses import dataclass
from pathlib import Path

import torch

from human2locoman.errors import ConfigError

log = logging.getLogger(__name__)
CPU_BF16_FLAGS = ("avx512_bf16", "amx_bf16")


@functools.cache
def cpu_has_bf16() -> bool:
    """True when the CPU has native bf16 arithmetic (AVX-512 BF16 or AMX), read from /proc/cpuinfo."""
    try:
        flags = Path("/proc/cpuinfo").read_text().split()
    except OSError:
        return False
    return any(flag in flags for flag in CPU_BF16_FLAGS)


def resolve_device(name: str, local_rank: int = 0) -> torch.device:
    """``auto`` -> CUDA when available, else CPU; ``cuda`` picks the process's local GPU."""
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda":
        if not torch.cuda.is_available():
            raise ConfigError("device: cuda requested but no CUDA device is available (use device=cpu or auto)")
        return torch.device("cuda", local_rank % torch.cuda.device_count())
    if name == "cpu":
        return torch.device("cpu")
    raise ConfigError(f"device must be auto, cpu or cuda, got {name!r}")


def bf16_supported(device: torch.device) -> bool:
    """Whether bf16 autocast runs natively on ``device``."""
    if device.type == "cuda":
        return bool(torch.cuda.is_bf16_supported())
    return cpu_has_bf16()


@dataclass(frozen=True)
class Precision:
    """The resolved numeric setup of a run: its device and autocast dtype (None = fp32)."""

    device: torch.device
    autocast_dtype: torch.dtype | None

    @property
    def name(self) -> str:
        return "bf16" if self.autocast_dtype == torch.bfloat16 else "fp32"

    def autocast(self) -> contextlib.AbstractContextManager[None]:
        """Autocast context for forward + loss (a no-op in fp32)."""
        if self.autocast_dtype is None:
            return contextlib.nullcontext()
        return torch.autocast(device_type=self.device.type, dtype=self.autocast_dtype)


def resolve_precision(precision: str, device: torch.device) -> Precision:
    """``auto`` -> bf16 where the hardware supports it natively, else fp32; ``bf16`` forces it."""
    if precision not in ("auto", "fp32", "bf16"):
        raise ConfigError(f"precision must be auto, fp32 or bf16, got {precision!r}")
    use_bf16 = precision == "bf16" or (precision == "auto" and bf16_supported(device))
    if precision == "bf16" and not bf16_supported(device):
        if device.type == "cuda":
            raise ConfigError("precision: bf16 requested but this GPU does not support it (use fp32 or auto)")
        log.warning("precision: this CPU has no native bf16; bf16 autocast will be slow")
    return Precision(device=device, autocast_dtype=torch.bfloat16 if use_bf16 else None)
