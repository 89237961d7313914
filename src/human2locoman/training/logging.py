"""Watching a run: a tqdm progress bar (loss, ETA) and TensorBoard scalars, on the main process only."""

from __future__ import annotations

import logging
from collections.abc import Mapping
from pathlib import Path
from types import TracebackType
from typing import Any

from tqdm import tqdm

log = logging.getLogger(__name__)
TENSORBOARD_DIR = "tensorboard"


class RunLogger:
    """Scalars to ``RUN_DIR/tensorboard`` and a progress bar over ``[start_step, total_steps)``.

    ``enabled=False`` (ranks other than 0) makes every method a no-op.
    """

    def __init__(
        self, run_dir: Path, start_step: int, total_steps: int, *, enabled: bool = True, progress: bool = True
    ) -> None:
        self.enabled = enabled
        self._writer: Any = None
        self._bar: tqdm[Any] | None = None
        if not enabled:
            return
        from torch.utils.tensorboard import SummaryWriter

        self._writer = SummaryWriter(log_dir=str(run_dir / TENSORBOARD_DIR), purge_step=start_step or None)
        if progress:
            self._bar = tqdm(
                total=total_steps, initial=start_step, desc="train", unit="step", dynamic_ncols=True, leave=True
            )

    def scalars(self, step: int, values: Mapping[str, float], prefix: str = "") -> None:
        """Write ``values`` as TensorBoard scalars ``<prefix><name>`` at ``step``."""
        if self._writer is None:
            return
        for name, value in values.items():
            self._writer.add_scalar(f"{prefix}{name}", value, step)

    def advance(self, loss: float, val_loss: float | None = None) -> None:
        """One step done: move the bar and show the latest losses."""
        if self._bar is None:
            return
        postfix = {"loss": f"{loss:.4f}"}
        if val_loss is not None:
            postfix["val"] = f"{val_loss:.4f}"
        self._bar.set_postfix(postfix, refresh=False)
        self._bar.update(1)

    def message(self, text: str) -> None:
        """A line above the bar (or to the log when there is none)."""
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.write(text)
        else:
            log.info(text)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        if self._writer is not None:
            self._writer.flush()
            self._writer.close()
            self._writer = None

    def __enter__(self) -> RunLogger:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self.close()
