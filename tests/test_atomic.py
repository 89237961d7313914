"""human2locoman.atomic: the target holds the old content or the complete new one, never a partial one."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from human2locoman import atomic


def test_write_text_creates_and_replaces(tmp_path: Path) -> None:
    target = tmp_path / "stats.json"
    atomic.write_text(target, '{"a": 1}')
    assert target.read_text() == '{"a": 1}'
    atomic.write_text(target, "ünïcode\n")
    assert target.read_text(encoding="utf-8") == "ünïcode\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stats.json"]


def test_failing_writer_keeps_old_file_and_leaves_no_tmp(tmp_path: Path) -> None:
    target = tmp_path / "report.md"
    target.write_text("old")
    seen: list[Path] = []
    with pytest.raises(RuntimeError, match="disk full"), atomic.writing(target) as tmp:
        seen.append(tmp)
        tmp.write_text("half of the new")
        assert target.read_text() == "old"
        raise RuntimeError("disk full")
    assert target.read_text() == "old"
    assert seen and seen[0].parent == tmp_path and seen[0] != target
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.md"]


def test_failing_writer_without_old_file_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "result.json"
    with pytest.raises(KeyboardInterrupt), atomic.writing(target) as tmp:
        tmp.write_bytes(b"{")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_writer_that_opens_nothing_fails_and_keeps_old_file(tmp_path: Path) -> None:
    target = tmp_path / "episode.hdf5"
    target.write_bytes(b"old")
    with pytest.raises(FileNotFoundError), atomic.writing(target):
        pass
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["episode.hdf5"]


def test_replace_moves_tmp_onto_target(tmp_path: Path) -> None:
    tmp, target = tmp_path / ".x.tmp", tmp_path / "x"
    tmp.write_bytes(b"new")
    target.write_bytes(b"old")
    atomic.replace(tmp, target)
    assert target.read_bytes() == b"new"
    assert not tmp.exists()


def test_fsync_path_accepts_files_and_directories(tmp_path: Path) -> None:
    file = tmp_path / "f"
    file.write_bytes(b"x")
    atomic.fsync_path(file)
    atomic.fsync_path(tmp_path)
    with pytest.raises(FileNotFoundError):
        atomic.fsync_path(tmp_path / "missing")


def test_tmp_is_hidden_and_per_process(tmp_path: Path) -> None:
    with atomic.writing(tmp_path / "plan.json") as tmp:
        tmp.write_text("{}")
        assert tmp.name.startswith(".plan.json")
        assert str(os.getpid()) in tmp.name
    assert (tmp_path / "plan.json").read_text() == "{}"
