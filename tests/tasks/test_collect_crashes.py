"""``collect`` after a crash (power cut, kill -9): the log and the episodes agree, nothing is left running or behind."""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest

from human2locoman.tasks.collect import LOG_FILE, CollectConfig, collect

pytestmark = pytest.mark.usefixtures("fake_demonstrations")


def seeds_on_disk(out: Path) -> list[int]:
    seeds = []
    for path in sorted(out.glob("episode_*.hdf5")):
        with h5py.File(path) as f:
            seeds.append(int(f.attrs["seed"]))
    return sorted(seeds)


def log_seeds(out: Path) -> list[int]:
    return sorted(json.loads(line)["seed"] for line in (out / LOG_FILE).read_text().splitlines())


def warnings(caplog: pytest.LogCaptureFixture) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]


def test_a_torn_last_log_line_is_ignored_with_one_warning(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    out = tmp_path / "episodes"
    collect(CollectConfig(episodes=2, out=out, progress=False))
    with (out / LOG_FILE).open("a") as log:
        log.write('{"seed": 2, "succ')  # the power went while this line was written
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        entries = collect(CollectConfig(episodes=3, out=out, progress=False))
    [warning] = warnings(caplog)
    assert f"{LOG_FILE}:3" in warning and "torn" in warning
    assert [e["seed"] for e in entries] == [2]
    assert seeds_on_disk(out) == log_seeds(out) == [0, 1, 2]


def test_a_last_log_line_without_its_newline_is_kept_and_ended(tmp_path: Path) -> None:
    out = tmp_path / "episodes"
    collect(CollectConfig(episodes=2, out=out, progress=False))
    log = out / LOG_FILE
    log.write_text(log.read_text().rstrip("\n"))  # cut just before the newline
    assert [e["seed"] for e in collect(CollectConfig(episodes=3, out=out, progress=False))] == [2]
    assert seeds_on_disk(out) == log_seeds(out) == [0, 1, 2]


def test_an_episode_on_disk_counts_even_when_the_log_missed_it(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    out = tmp_path / "episodes"
    collect(CollectConfig(episodes=2, out=out, progress=False))
    log = out / LOG_FILE
    log.write_text(log.read_text().splitlines(keepends=True)[0])  # killed after moving seed 1's episode in place
    with caplog.at_level(logging.WARNING):
        entries = collect(CollectConfig(episodes=3, out=out, progress=False))
    assert [e["seed"] for e in entries] == [2]
    assert seeds_on_disk(out) == log_seeds(out) == [0, 1, 2], "each seed once, and the log knows every episode"
    assert any("missing from the log" in w and "seeds 1" in w for w in warnings(caplog))
    assert collect(CollectConfig(episodes=3, out=out, progress=False)) == []


def test_every_log_line_is_on_disk_before_the_next_seed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "episodes"
    synced: list[str] = []
    fsync = os.fsync

    def spy(fd: int) -> None:
        synced.append(os.readlink(f"/proc/self/fd/{fd}"))
        fsync(fd)

    monkeypatch.setattr(os, "fsync", spy)
    collect(CollectConfig(episodes=3, out=out, progress=False))
    assert sum(Path(name).name == LOG_FILE for name in synced) == 3


def test_staging_folders_a_killed_run_left_are_removed(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    out = tmp_path / "episodes"
    for stale in (out / ".stage-k1ll3d" / "1234", out / ".stage" / "0"):
        stale.mkdir(parents=True)
        (stale / "staged_5.hdf5").write_bytes(b"half an episode")
    with caplog.at_level(logging.WARNING):
        collect(CollectConfig(episodes=1, out=out, progress=False))
    assert not list(out.glob(".stage*"))
    assert any(".stage-k1ll3d" in w for w in warnings(caplog))
    assert seeds_on_disk(out) == [0]


ORPHAN = """
import os, signal, sys, time, multiprocessing as mp
from human2locoman.tasks.collect import die_with_parent
if __name__ == "__main__":
    initializer = die_with_parent if sys.argv[1] == "with" else None
    pool = mp.get_context("spawn").Pool(1, initializer=initializer, initargs=(os.getpid(),))
    pool.apply(time.sleep, (0.0,))
    pool.apply_async(time.sleep, (60.0,))
    print(pool._pool[0].pid, flush=True)
    time.sleep(0.5)
    os.kill(os.getpid(), signal.SIGKILL)
"""


def is_running(pid: int) -> bool:
    """True while ``pid`` exists and is not a zombie (an orphan's zombie waits for whoever adopted it)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG and /proc are Linux only")
@pytest.mark.parametrize("initializer", ["with", "without"])
def test_a_worker_dies_with_its_killed_parent(tmp_path: Path, initializer: str) -> None:
    script, errors = tmp_path / "orphan.py", tmp_path / "stderr.txt"
    script.write_text(ORPHAN)
    with errors.open("w") as stderr:  # the worker inherits the pipes: read the parent's line, not until EOF
        parent = subprocess.Popen([sys.executable, str(script), initializer], stdout=subprocess.PIPE, stderr=stderr)
        assert parent.stdout is not None
        line = parent.stdout.readline()
        parent.stdout.close()
        assert parent.wait(timeout=120) == -signal.SIGKILL, errors.read_text()
    worker = int(line)
    deadline = time.monotonic() + 10.0
    while is_running(worker) and time.monotonic() < deadline:
        time.sleep(0.05)
    orphaned = is_running(worker)
    if orphaned:
        os.kill(worker, signal.SIGKILL)
    assert orphaned == (initializer == "without"), "without the initializer the worker outlives its parent"
