"""End to end: a fake Vision Pro drives the simulation into valid episodes; a killed recorder loses only
the episode in progress; the CLI records and replays."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from human2locoman.cli import main
from human2locoman.contract import active_hands
from human2locoman.data.episode import list_episodes, next_episode_path, read_episode
from human2locoman.data.validate import check_episode
from human2locoman.embodiments import default_registry
from human2locoman.teleop.loop import LoopConfig, TeleopLoop
from human2locoman.teleop.mapping import HumanMapper, RobotMapper
from human2locoman.teleop.net import ListenerConfig
from human2locoman.teleop.recorder import EpisodeRecorder
from human2locoman.teleop.robots import EnvRobot
from human2locoman.teleop.sources.avp import AVPSource, FakeVisionPro
from human2locoman.teleop.sources.scripted import ScriptedSource, SwayOperator

os.environ.setdefault("MUJOCO_GL", "egl")


def sim_robot(body: str, mode: str, fps: float) -> EnvRobot:
    from human2locoman.sim.env import EnvConfig, H2LEnv

    return EnvRobot(H2LEnv(EnvConfig.quick(body, mode, fps=fps)))  # type: ignore[arg-type]


@pytest.mark.parametrize(("body", "mode"), [("human", "bimanual"), ("locoman", "unimanual-right")])
def test_fake_vision_pro_drives_the_sim_into_a_valid_episode(tmp_path: Path, body: str, mode: str) -> None:
    fps = 10.0
    embodiment = default_registry().find(body, mode)
    scripted = ScriptedSource(SwayOperator(period_s=1.0), fps=60.0)
    with FakeVisionPro(scripted.frames, ListenerConfig(port=0), fps=60.0) as server:
        source = AVPSource("127.0.0.1", server.port)
        robot = sim_robot(body, mode, fps)
        mapper = HumanMapper() if body == "human" else RobotMapper(mode)
        config = LoopConfig(fps=fps, auto_start=True, max_episode_s=1.0, episodes=1)
        recorder = EpisodeRecorder(tmp_path, embodiment, fps, task="toy", operator="fake-avp")
        loop = TeleopLoop(source, robot, mapper, active_hands(mode), config, recorder)
        try:
            ticks = loop.run(realtime=True, max_ticks=200)
        finally:
            source.close()
            robot.close()
    assert loop.saved == [tmp_path / "episode_0.hdf5"]
    assert ticks < 200
    assert check_episode(loop.saved[0]) == []
    episode = read_episode(loop.saved[0])
    assert episode.length == 10
    assert np.ptp(episode.actions["eef"][:, 0]) > 0.005
    assert np.ptp(episode.proprio["eef"][:, 0]) > 0.002
    assert source.stats.accepted > 0 and source.stats.dropped == 0


def teleop_args(out: Path, *extra: str) -> list[str]:
    return ["teleop", "--source", "scripted", "--robot", "kinematic", "--task", "toy", "--mode", "unimanual-left",
            "--out", str(out), *extra]  # fmt: skip


def test_a_recorder_killed_mid_episode_leaves_finished_episodes_valid(tmp_path: Path) -> None:
    out = tmp_path / "episodes"
    command = [sys.executable, "-m", "human2locoman.cli", *teleop_args(out, "--episodes", "40", "--episode-s", "3.1")]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 90.0
        while time.monotonic() < deadline and len(list(out.glob("episode_*.hdf5"))) < 3:
            time.sleep(0.02)
        os.kill(process.pid, signal.SIGKILL)
    finally:
        process.wait(timeout=30)
    assert process.returncode == -signal.SIGKILL
    finished = list_episodes(out)
    assert len(finished) >= 3
    assert [p.name for p in finished] == [f"episode_{i}.hdf5" for i in range(len(finished))]
    for path in finished:
        assert check_episode(path) == []
    assert next_episode_path(out) == out / f"episode_{len(finished)}.hdf5"
    assert main(teleop_args(out, "--episodes", "1", "--episode-s", "0.5")) == 0
    assert check_episode(out / f"episode_{len(finished)}.hdf5") == []


def _default_sigint() -> None:
    """In the child: Ctrl-C's default disposition, whatever the test process inherited (an ignored SIGINT is
    inherited by a child, and Python then installs no KeyboardInterrupt handler)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_says_the_episode_in_progress_is_discarded(tmp_path: Path) -> None:
    out = tmp_path / "episodes"
    # a 60 s episode: the interrupt lands in it however slowly a loaded machine passes the stderr line on
    episode = teleop_args(out, "--episodes", "1", "--episode-s", "60", "--realtime")
    command = [sys.executable, "-m", "human2locoman.cli", *episode]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                               preexec_fn=_default_sigint)  # fmt: skip
    assert process.stderr is not None
    lines: list[str] = []
    for line in process.stderr:  # until it starts recording (gesture at 0.5 s), then a little longer
        lines.append(line)
        if "teleop: recording" in line:
            time.sleep(0.5)
            process.send_signal(signal.SIGINT)
            break
    lines += process.stderr.readlines()
    process.stderr.close()
    assert process.wait(timeout=30) == 130
    [discarded] = [line for line in lines if "discarded" in line]
    said = re.fullmatch(r"teleop: interrupted: episode 1 of this session discarded \((\d+) frames, not saved\)\n",
                        discarded)  # fmt: skip
    assert said is not None and int(said[1]) >= 10
    assert lines[-1] == "h2l: interrupted\n" and "Traceback" not in "".join(lines)
    assert not list(out.glob("episode_*"))  # (out itself is removed again: the run wrote nothing)


def test_an_unreadable_episode_file_is_moved_aside_not_replaced(tmp_path: Path) -> None:
    out = tmp_path / "episodes"
    out.mkdir()
    truncated = b"\x89HDF\r\n\x1a\n" + b"\x00" * 64
    (out / "episode_0.hdf5").write_bytes(truncated)
    assert main(teleop_args(out, "--episodes", "1", "--episode-s", "0.5")) == 0
    assert check_episode(out / "episode_0.hdf5") == []
    [aside] = out.glob("episode_0.hdf5.unreadable-*")
    assert aside.read_bytes() == truncated


def test_cli_records_a_stream_and_replays_it_to_the_same_episodes(tmp_path: Path) -> None:
    stream = tmp_path / "stream.npz"
    assert (
        main(teleop_args(tmp_path / "live", "--episodes", "1", "--episode-s", "1", "--record-stream", str(stream))) == 0
    )
    replay = teleop_args(tmp_path / "replay", "--episodes", "1")
    replay[replay.index("scripted")] = "replay"
    assert main([*replay, "--stream", str(stream)]) == 0
    live, again = (
        read_episode(tmp_path / "live" / "episode_0.hdf5"),
        read_episode(tmp_path / "replay" / "episode_0.hdf5"),
    )
    for key in live.actions:
        assert np.array_equal(live.actions[key], again.actions[key])


@pytest.mark.parametrize("flag", ["--record-stream", "--view"])
def test_an_existing_stream_or_video_file_is_never_replaced(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], flag: str
) -> None:
    mine = tmp_path / "mine.bin"
    mine.write_bytes(b"the user's file")
    assert main(teleop_args(tmp_path / "out", "--episodes", "1", "--episode-s", "0.5", flag, str(mine))) == 2
    assert mine.read_bytes() == b"the user's file"
    [error] = capsys.readouterr().err.strip().splitlines()
    assert flag in error and "mine.bin" in error and "exists" in error
    assert not list((tmp_path / "out").glob("episode_*.hdf5"))


def test_cli_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    replay = teleop_args(tmp_path, "--episodes", "1")
    replay[replay.index("scripted")] = "replay"
    assert main(replay) == 2
    assert main([*replay, "--stream", str(tmp_path / "missing.npz")]) == 2
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    assert main([*replay, "--stream", str(tmp_path / "bad.npz")]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 3
    assert "--stream" in errors[0] and "missing.npz" in errors[1] and "bad.npz" in errors[2]


def test_cli_teleoperates_from_a_vision_pro(tmp_path: Path) -> None:
    scripted = ScriptedSource(SwayOperator(), fps=60.0)
    with FakeVisionPro(scripted.frames, ListenerConfig(port=0), fps=60.0) as server:
        args = teleop_args(tmp_path, "--episodes", "1", "--episode-s", "0.5", "--auto-start", "--fps", "30")
        args[args.index("scripted")] = "avp"
        assert main([*args, "--avp-ip", "127.0.0.1", "--avp-port", str(server.port)]) == 0
    episode = read_episode(tmp_path / "episode_0.hdf5")
    assert episode.length == 15 and episode.metadata["task"] == "toy"
    assert np.ptp(episode.actions["eef"][:, 6]) > 0.001
