"""Output directories: a bad --out is one line, finished results are kept, one writer at a time (``outdir``)."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from human2locoman import outdir
from human2locoman.cli import main
from human2locoman.errors import ConfigError

COMMANDS = {
    "sim view": ["sim", "view", "--embodiment", "human", "--seconds", "0.1"],
    "train": ["train", "--preset", "mxt-scratch-smoke", "--data", "{missing}"],
    "eval": ["eval", "--checkpoint", "{missing}"],
    "experiment": ["experiment", "--task", "no_such_task"],
    "demo": ["demo", "--preset", "smoke", "--seed", "-1"],
    "collect scripted": ["collect", "scripted", "--task", "no_such_task", "--episodes", "1"],
    "collect human": ["collect", "human", "--source", "replay", "--task", "toy", "--mode", "unimanual-right"],
    "teleop": ["teleop", "--source", "replay", "--task", "toy", "--mode", "unimanual-left"],
}
"""Every command that takes --out; each would otherwise fail on another option, so only --out is checked first."""
LOCKED = [name for name in COMMANDS if name != "sim view"]


def run(argv: list[str], tmp_path: Path, out: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    code = main([a.format(missing=tmp_path / "missing") for a in argv] + ["--out", str(out)])
    return code, capsys.readouterr().err.strip()


@pytest.fixture
def holder(tmp_path: Path) -> Iterator[tuple[Path, int]]:
    """A directory whose lock another live process holds; yields it with that process's PID."""
    out = tmp_path / "busy"
    code = "import sys, time; from pathlib import Path; from human2locoman import outdir\n"
    code += "with outdir.claim(Path(sys.argv[1])):\n    print('locked', flush=True); time.sleep(120)"
    process = subprocess.Popen([sys.executable, "-c", code, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert process.stdout is not None and process.stdout.readline().strip() == "locked"
        yield out, process.pid
    finally:
        process.kill()
        process.wait(timeout=30)


def dead_pid() -> int:
    process = subprocess.Popen([sys.executable, "-c", "pass"])
    process.wait(timeout=30)
    return process.pid


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("kind", ["a file", "under a file"])
def test_a_bad_out_is_one_line_naming_it(
    command: str, kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    out = blocker if kind == "a file" else blocker / "run"
    code, err = run(COMMANDS[command], tmp_path, out, capsys)
    assert code == 2 and len(err.splitlines()) == 1, err
    assert f"--out {out}:" in err and ("not a directory" in err or "cannot create" in err), err
    assert blocker.read_text() == "not a directory"


def test_prepare_creates_parents_and_names_the_reason(tmp_path: Path) -> None:
    assert outdir.prepare(tmp_path / "a" / "b") == tmp_path / "a" / "b"
    assert (tmp_path / "a" / "b").is_dir()
    (tmp_path / "file").write_text("")
    with pytest.raises(ConfigError, match=r"cannot create the directory \(Not a directory\)"):
        outdir.prepare(tmp_path / "file" / "run")


def test_a_claim_leaves_no_empty_folder_it_created(tmp_path: Path) -> None:
    with pytest.raises(ConfigError), outdir.claim(tmp_path / "a" / "b"):
        raise ConfigError("a bad option")
    assert list(tmp_path.iterdir()) == []
    with outdir.claim(tmp_path / "a" / "b") as out:
        (out / "result.json").write_text("{}")
    assert [p.name for p in (tmp_path / "a" / "b").iterdir()] == ["result.json"]


def test_an_unwritable_out_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(outdir.os, "access", lambda path, mode: False)  # as root, permissions do not stop us
    with pytest.raises(ConfigError, match=f"--out {tmp_path}: not writable"):
        outdir.prepare(tmp_path)


@pytest.mark.parametrize("command", LOCKED)
def test_a_second_process_is_refused_naming_the_owner(
    command: str, holder: tuple[Path, int], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, pid = holder
    code, err = run(COMMANDS[command], tmp_path, out, capsys)
    assert code == 2 and len(err.splitlines()) == 1, err
    assert f"--out {out}: in use by process {pid}" in err, err
    assert (out / outdir.LOCK_FILE).read_text().strip() == str(pid)


def test_a_stale_lock_is_taken_over_with_one_message(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    stale = dead_pid()
    tmp_path.joinpath(outdir.LOCK_FILE).write_text(f"{stale}\n")
    with caplog.at_level(logging.WARNING, logger="human2locoman.outdir"), outdir.claim(tmp_path):
        assert (tmp_path / outdir.LOCK_FILE).read_text().strip() == str(os.getpid())
    messages = [r.getMessage() for r in caplog.records]
    assert len(messages) == 1 and f"process {stale}" in messages[0] and "\n" not in messages[0]
    assert not (tmp_path / outdir.LOCK_FILE).exists(), "released on exit"
    with outdir.claim(tmp_path):  # and taken again
        pass


@pytest.mark.parametrize(
    ("command", "result"),
    [("train", "checkpoints/last"), ("eval", "eval.json")],
)
def test_finished_results_are_refused_without_overwrite(
    command: str, result: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "done"
    (out / result).parent.mkdir(parents=True)
    (out / result).mkdir() if result.endswith("last") else (out / result).write_text("{}")
    code, err = run(COMMANDS[command], tmp_path, out, capsys)
    assert code == 2 and len(err.splitlines()) == 1, err
    assert f"--out {out}: holds the results of an earlier run ({out / result})" in err and "--overwrite" in err, err
    assert ("--resume" in err) == (command == "train")
    code, err = run([*COMMANDS[command], "--overwrite"], tmp_path, out, capsys)
    assert code == 2 and str(tmp_path / "missing") in err, "--overwrite passes on to the next check"
