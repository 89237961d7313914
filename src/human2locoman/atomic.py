"""Atomic file writes: a reader finds the previous file or the complete new one, never a half-written one.

The new content goes to a hidden temporary sibling (same directory, so the rename cannot cross file systems),
which is fsynced, renamed over the target and followed by an fsync of the directory, so that the rename itself
survives a power cut. A writer that fails leaves the previous file intact and no temporary file behind.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def fsync_path(path: str | Path) -> None:
    """Flush ``path`` (a file or a directory) to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def replace(tmp: str | Path, path: str | Path) -> None:
    """Move the finished file ``tmp`` onto ``path`` durably: fsync ``tmp``, rename, fsync the directory."""
    fsync_path(tmp)
    os.replace(tmp, path)
    fsync_path(Path(path).parent)


@contextmanager
def writing(path: str | Path) -> Iterator[Path]:
    """The temporary path to write ``path``'s new content to; on exit it replaces ``path``.

    If the block raises, the temporary file is removed and ``path`` is left as it was. The caller closes
    whatever it opened on the temporary path inside the block.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        yield tmp
        replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (its directory must exist)."""
    with writing(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
