"""Frames decoded and resized once per (dataset directory, view, resolution), memory-mapped.

Decoding a JPEG per sample starves training on few cores, so :func:`open_frame_cache` writes every
frame of a view, already at the training resolution, into one uint8 ``.npy`` array ``(N_frames, H, W, 3)``
with a JSON manifest that lists the episodes (file, source signature, length, first row). The cache is
reused while the manifest matches the sources and rebuilt when any of them changes. A build holds a
file lock (so parallel processes build it once) and is atomic: the array is written under a temporary
name and renamed, then the manifest is replaced; the manifest names the array it belongs to, so a
killed build never leaves a half cache in use.

Two :class:`~human2locoman.data.dataset.FrameSource` implementations read frames: :class:`CachedFrames`
(from caches) and :class:`DecodedFrames` (decode and resize per call, the ``cache: off`` path).
"""

from __future__ import annotations

import fcntl
import json
import os
import time
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from human2locoman import atomic
from human2locoman.data.episode import EpisodeFile, decode_jpeg
from human2locoman.data.transforms import resize
from human2locoman.embodiments import Registry
from human2locoman.errors import DataError

FORMAT = "h2l-frame-cache"
VERSION = 1
DECODE_THREADS = 4
DECODE_BATCH = 64


@dataclass(frozen=True)
class CacheSource:
    """An episode to cache: its file, source signature and number of frames."""

    path: Path
    signature: str
    length: int


@dataclass(frozen=True)
class FrameCache:
    """A built cache: its array file, the first row of each cached episode, and episodes that failed.

    ``failed`` maps an episode path to the reason it could not be decoded (only with ``skip_bad``).
    """

    array_path: Path
    manifest_path: Path
    starts: Mapping[Path, int]
    failed: Mapping[Path, str]


def open_frame_cache(
    cache_dir: Path,
    view: str,
    size: tuple[int, int],
    sources: Sequence[CacheSource],
    *,
    registry: Registry,
    skip_bad: bool = False,
    progress: bool = True,
) -> FrameCache:
    """The cache of ``view`` at ``size = (H, W)`` over ``sources`` (one directory), built if missing or stale.

    An episode that fails to decode raises ``DataError``, or with ``skip_bad`` is logged and left out.
    ``OSError`` means the cache directory cannot be written.
    """
    cache_dir.mkdir(parents=True, exist_ok=True)
    stem = f"{view}_{size[0]}x{size[1]}"
    manifest_path = cache_dir / f"{stem}.json"
    entries = [{"file": s.path.name, "signature": s.signature, "length": s.length} for s in sources]
    with _locked(cache_dir / f"{stem}.lock"):
        found = _read_manifest(manifest_path)
        if found is not None and _matches(found, cache_dir, view, size, entries):
            manifest = found
        else:
            manifest = _build(cache_dir, stem, view, size, sources, entries, registry, skip_bad, progress)
            atomic.write_text(manifest_path, json.dumps(manifest, indent=1))
            for stale in cache_dir.glob(f"{stem}-*.npy"):
                if stale.name != manifest["array"]:
                    stale.unlink(missing_ok=True)
    by_name = {s.path.name: s.path for s in sources}
    return FrameCache(
        array_path=cache_dir / manifest["array"],
        manifest_path=manifest_path,
        starts={by_name[e["file"]]: int(e["start"]) for e in manifest["episodes"] if "failed" not in e},
        failed={by_name[e["file"]]: str(e["failed"]) for e in manifest["episodes"] if "failed" in e},
    )


@contextmanager
def _locked(path: Path) -> Iterator[None]:
    with path.open("a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _read_manifest(path: Path) -> dict[str, Any] | None:
    try:
        manifest = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return manifest if isinstance(manifest, dict) else None


def _matches(
    manifest: dict[str, Any], cache_dir: Path, view: str, size: tuple[int, int], entries: list[dict[str, Any]]
) -> bool:
    if manifest.get("format") != FORMAT or manifest.get("version") != VERSION:
        return False
    if manifest.get("view") != view or manifest.get("size") != list(size):
        return False
    cached = [{k: e.get(k) for k in ("file", "signature", "length")} for e in manifest.get("episodes", [])]
    if cached != entries:
        return False
    try:
        array = np.load(cache_dir / str(manifest["array"]), mmap_mode="r")
    except (OSError, ValueError, KeyError):
        return False
    return bool(array.shape == (manifest.get("frames"), *size, 3) and array.dtype == np.uint8)


def _build(
    cache_dir: Path,
    stem: str,
    view: str,
    size: tuple[int, int],
    sources: Sequence[CacheSource],
    entries: list[dict[str, Any]],
    registry: Registry,
    skip_bad: bool,
    progress: bool,
) -> dict[str, Any]:
    """Decode every frame into a new array file; returns its manifest (not yet written)."""
    starts = np.concatenate([[0], np.cumsum([s.length for s in sources])]).astype(int)
    total = int(starts[-1])
    array_name = f"{stem}-{os.getpid()}-{time.time_ns():x}.npy"
    episodes = [dict(e, start=int(start)) for e, start in zip(entries, starts[:-1], strict=True)]
    with atomic.writing(cache_dir / array_name) as tmp:
        array = np.lib.format.open_memmap(tmp, mode="w+", dtype=np.uint8, shape=(total, *size, 3))
        bar = tqdm(
            total=total, desc=f"caching {view} frames at {size[0]}x{size[1]}", unit="frame", disable=not progress
        )
        with bar, ThreadPoolExecutor(DECODE_THREADS) as pool:
            for source, entry in zip(sources, episodes, strict=True):
                rows = array[entry["start"] : entry["start"] + source.length]
                try:
                    _decode_episode(source.path, view, size, rows, registry, pool, bar)
                except DataError as exc:
                    if not skip_bad:
                        raise
                    entry["failed"] = str(exc)
        array.flush()
        del array
    return {
        "format": FORMAT,
        "version": VERSION,
        "view": view,
        "size": list(size),
        "frames": total,
        "array": array_name,
        "episodes": episodes,
    }


def _decode_episode(
    path: Path,
    view: str,
    size: tuple[int, int],
    out: np.ndarray,
    registry: Registry,
    pool: ThreadPoolExecutor,
    bar: tqdm,
) -> None:
    """Decode and resize every frame of ``view`` into ``out`` ``(T, H, W, 3)``; JPEG decoding runs on ``pool``."""

    def decode(item: tuple[int, bytes]) -> np.ndarray:
        t, data = item
        return resize(decode_jpeg(np.frombuffer(data, dtype=np.uint8), path, f"{view}[{t}]"), size)

    with EpisodeFile(path, registry=registry) as episode:
        if episode.length != len(out):
            raise DataError(path, f"has {episode.length} frames, expected {len(out)} (changed while caching)")
        for first in range(0, episode.length, DECODE_BATCH):
            steps = range(first, min(first + DECODE_BATCH, episode.length))
            encoded = [episode.encoded_image(view, t) for t in steps]
            if all(data is not None for data in encoded):
                frames = list(pool.map(decode, zip(steps, encoded, strict=True)))
            else:
                frames = [resize(episode.image(view, t), size) for t in steps]
            out[first : first + len(frames)] = frames
            bar.update(len(frames))


class CachedFrames:
    """Frames of one view read from caches; the arrays are memory-mapped lazily in each process."""

    def __init__(self, caches: Sequence[FrameCache]) -> None:
        self._arrays = [c.array_path for c in caches]
        self._where = {str(path): (i, start) for i, c in enumerate(caches) for path, start in c.starts.items()}
        self._open: dict[int, np.ndarray] = {}

    def __contains__(self, episode: Path) -> bool:
        return str(episode) in self._where

    def __getstate__(self) -> dict[str, Any]:
        return dict(self.__dict__, _open={})

    def frame(self, episode: Path, t: int) -> np.ndarray:
        """``(H, W, 3)`` uint8 (a read-only view of the cache)."""
        index, start = self._where[str(episode)]
        if index not in self._open:
            self._open[index] = np.load(self._arrays[index], mmap_mode="r")
        return np.asarray(self._open[index][start + t])


class DecodedFrames:
    """Frames of one view decoded from the episode files and resized on every call (no cache)."""

    def __init__(self, view: str, size: tuple[int, int], registry: Registry) -> None:
        self.view = view
        self.size = size
        self._registry = registry
        self._files: dict[str, EpisodeFile] = {}

    def __getstate__(self) -> dict[str, Any]:
        return dict(self.__dict__, _files={})

    def frame(self, episode: Path, t: int) -> np.ndarray:
        """``(H, W, 3)`` uint8."""
        key = str(episode)
        if key not in self._files:
            self._files[key] = EpisodeFile(episode, registry=self._registry)
        return resize(self._files[key].image(self.view, t), self.size)
