"""Looking at rollouts: mp4 videos (imageio-ffmpeg, H.264) and PNG contact sheets of camera views."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from types import TracebackType

import cv2
import imageio.v2 as imageio
import numpy as np

from human2locoman.errors import ConfigError

LABEL_HEIGHT = 14
BACKGROUND = 32


class Mp4Writer:
    """Streams ``(H, W, 3)`` uint8 frames into an H.264 mp4; odd sizes are padded to even ones."""

    def __init__(self, path: str | Path, fps: float) -> None:
        if not (np.isfinite(fps) and fps > 0):
            raise ConfigError(f"video fps must be positive, got {fps}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = imageio.get_writer(
            str(self.path), format="FFMPEG", mode="I", fps=fps, codec="libx264", macro_block_size=1
        )
        self.frames = 0

    def append(self, frame: np.ndarray) -> None:
        image = np.asarray(frame)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ConfigError(f"video frames must be (H, W, 3) uint8, got {image.shape} {image.dtype}")
        pad = ((0, image.shape[0] % 2), (0, image.shape[1] % 2), (0, 0))
        self._writer.append_data(np.pad(image, pad, mode="edge"))
        self.frames += 1

    def close(self) -> None:
        self._writer.close()

    def __enter__(self) -> Mp4Writer:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self.close()


def write_mp4(path: str | Path, frames: Iterable[np.ndarray], fps: float) -> Path:
    """Write ``frames`` to ``path``; returns the path."""
    with Mp4Writer(path, fps) as writer:
        for frame in frames:
            writer.append(frame)
    return Path(path)


def contact_sheet(rows: Mapping[str, Sequence[np.ndarray]], captions: Sequence[str] = ()) -> np.ndarray:
    """One image of labelled rows: ``rows[name]`` are the frames of one camera over time, left to right.

    Each tile keeps its size; columns are as wide as their widest tile. ``captions`` label the columns
    (e.g. the time of each sample). Returns ``(H, W, 3)`` uint8.
    """
    if not rows or not all(len(frames) for frames in rows.values()):
        raise ConfigError("a contact sheet needs at least one row with at least one frame")
    columns = max(len(frames) for frames in rows.values())
    widths = [max(frames[c].shape[1] for frames in rows.values() if c < len(frames)) for c in range(columns)]
    bands = []
    for name, frames in rows.items():
        height = max(frame.shape[0] for frame in frames)
        band = np.full((LABEL_HEIGHT + height, sum(widths), 3), BACKGROUND, dtype=np.uint8)
        x = 0
        for c, frame in enumerate(frames):
            band[LABEL_HEIGHT : LABEL_HEIGHT + frame.shape[0], x : x + frame.shape[1]] = frame
            caption = f"{name} {captions[c]}" if c < len(captions) else name
            _label(band, caption, x)
            x += widths[c]
        bands.append(band)
    return np.concatenate(bands, axis=0)


def write_png(path: str | Path, image: np.ndarray) -> Path:
    """Write an RGB image as PNG; returns the path."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(str(target), image)
    return target


def _label(band: np.ndarray, text: str, x: int) -> None:
    cv2.putText(band, text, (x + 2, LABEL_HEIGHT - 4), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (235, 235, 235), 1, cv2.LINE_AA)
