"""Recorded XR streams: a recorder wrapping any source, and a source replaying the file.

The file (``.npz``) stores what the teleop loop saw at each of its polls: the frames, and for each
frame the index of the poll that returned it (polls that returned nothing are implied). Replaying it
poll by poll therefore reproduces a run exactly, frame for frame and gap for gap. Keys: ``time (N,)``,
``head``, ``right_wrist``, ``left_wrist (N, 4, 4)``, ``right_landmarks``, ``left_landmarks (N, 25, 3)``,
``right_tracked``, ``left_tracked (N,)`` bool, ``poll (N,)`` int64, ``polls ()`` int64, ``version ()``.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from human2locoman import atomic
from human2locoman.errors import DataError, MessageError
from human2locoman.teleop.sources.base import XRSource
from human2locoman.teleop.xr import XRFrame

STREAM_VERSION = 1
_ARRAYS = ("time", "head", "right_wrist", "left_wrist", "right_landmarks", "left_landmarks")
_FLAGS = ("right_tracked", "left_tracked")


class StreamRecorder:
    """An :class:`XRSource` that passes ``source`` through and records every poll; :meth:`close` writes
    the file atomically (a crash before it leaves no partial file)."""

    def __init__(self, source: XRSource, path: str | Path) -> None:
        self.source = source
        self.path = Path(path)
        self._frames: list[XRFrame] = []
        self._poll_index: list[int] = []
        self._polls = 0
        self._closed = False

    def poll(self) -> XRFrame | None:
        frame = self.source.poll()
        if frame is not None:
            self._frames.append(frame)
            self._poll_index.append(self._polls)
        self._polls += 1
        return frame

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.source.close()
        self.save()

    def save(self) -> Path:
        """Write what was recorded so far to ``path`` (atomic: temporary file, fsync, rename)."""
        arrays: dict[str, np.ndarray] = {
            name: np.array([getattr(f, name) for f in self._frames], dtype=np.float64).reshape(
                len(self._frames), *_shape(name)
            )
            for name in _ARRAYS
        }
        for name in _FLAGS:
            arrays[name] = np.array([getattr(f, name) for f in self._frames], dtype=bool)
        arrays["poll"] = np.array(self._poll_index, dtype=np.int64)
        arrays["polls"] = np.array(self._polls, dtype=np.int64)
        arrays["version"] = np.array(STREAM_VERSION, dtype=np.int64)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with atomic.writing(self.path) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, allow_pickle=False, **arrays)
        return self.path


def _shape(name: str) -> tuple[int, ...]:
    return {"time": (), "right_landmarks": (25, 3), "left_landmarks": (25, 3)}.get(name, (4, 4))


class ReplaySource:
    """An :class:`XRSource` replaying a :class:`StreamRecorder` file poll by poll; None after the end.

    A malformed file raises :class:`DataError` naming the file and key; a frame that does not validate
    (e.g. a NaN written by another tool) raises it too, naming the frame.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        arrays = _load(self.path)
        self._frames: list[XRFrame] = []
        for i in range(len(arrays["time"])):
            fields: dict[str, Any] = {name: arrays[name][i] for name in _ARRAYS[1:]}
            fields.update({name: bool(arrays[name][i]) for name in _FLAGS})
            try:
                self._frames.append(XRFrame(time=float(arrays["time"][i]), **fields))
            except MessageError as exc:
                raise DataError(self.path, f"frame {i}: {exc}") from None
        self._poll_of = {int(p): i for i, p in enumerate(arrays["poll"])}
        self.polls = int(arrays["polls"])
        self._next = 0

    @property
    def finished(self) -> bool:
        return self._next >= self.polls

    def poll(self) -> XRFrame | None:
        index = self._poll_of.get(self._next)
        self._next += 1
        return None if index is None else self._frames[index]

    def close(self) -> None:
        """Nothing to release."""


def _load(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except FileNotFoundError:
        raise DataError(path, "no such XR stream file") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise DataError(path, f"not a readable XR stream file ({type(exc).__name__})") from None
    expected = {"poll": (-1,), "polls": (), "version": (), **{n: (-1,) for n in _FLAGS}}
    expected.update({n: (-1, *_shape(n)) for n in _ARRAYS})
    for key, shape in expected.items():
        if key not in arrays:
            raise DataError(path, "missing array", key)
        actual = arrays[key].shape
        if len(actual) != len(shape) or any(s not in (-1, a) for s, a in zip(shape, actual, strict=True)):
            raise DataError(path, f"shape {actual} does not match {shape}", key)
    if int(arrays["version"]) != STREAM_VERSION:
        raise DataError(path, f"unsupported stream version {int(arrays['version'])}", "version")
    n = len(arrays["time"])
    if any(len(arrays[k]) != n for k in (*_ARRAYS, *_FLAGS, "poll")):
        raise DataError(path, "arrays have different lengths")
    if n and (np.any(np.diff(arrays["poll"]) <= 0) or arrays["poll"][0] < 0 or arrays["poll"][-1] >= arrays["polls"]):
        raise DataError(path, "poll indices must increase within 0..polls-1", "poll")
    return arrays
