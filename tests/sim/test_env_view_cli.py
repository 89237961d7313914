"""``h2l sim view --out`` writes an mp4 of the scripted motion and a PNG contact sheet of every camera."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest

from human2locoman.cli import main
from human2locoman.sim.video import contact_sheet, write_mp4


@pytest.mark.parametrize(("body", "mode"), [("human", "bimanual"), ("locoman", "unimanual-left")])
def test_view_writes_video_and_contact_sheet(tmp_path: Path, body: str, mode: str) -> None:
    if body == "locoman":
        pytest.importorskip("human2locoman.sim.robot", exc_type=ImportError)
    out = tmp_path / "view"
    assert main(["sim", "view", "--embodiment", body, "--mode", mode, "--seconds", "1", "--out", str(out)]) == 0
    video = out / f"view_{body}_{mode}.mp4"
    sheet = out / f"view_{body}_{mode}_cameras.png"
    frames = imageio.mimread(str(video))
    assert len(frames) == 30, "1 s at 30 Hz"
    assert not np.array_equal(frames[0], frames[-1]), "the scripted motion does not move"
    image = imageio.imread(str(sheet))
    rows = 2 if body == "human" else 4  # main + third person, and the two wrist cameras of the robot
    assert image.shape[0] > rows * 100 and image.shape[1] >= 4 * 320


def test_view_opens_the_passive_viewer_when_a_display_exists(monkeypatch: pytest.MonkeyPatch) -> None:
    import mujoco.viewer

    opened: list[FakeViewer] = []

    class FakeViewer:
        def __init__(self, model: object, data: object) -> None:
            self.data = data
            self.syncs = 0
            opened.append(self)

        def __enter__(self) -> FakeViewer:
            return self

        def __exit__(self, *exc: object) -> None:
            return None

        def is_running(self) -> bool:
            return self.syncs < 5

        def sync(self) -> None:
            self.syncs += 1

    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(mujoco.viewer, "launch_passive", FakeViewer)
    assert main(["sim", "view", "--embodiment", "human", "--mode", "unimanual-right", "--seconds", "1"]) == 0
    assert len(opened) == 1 and opened[0].syncs == 5
    assert opened[0].data.time == pytest.approx(5 / 30.0, abs=0.0025), "one env step per viewer frame"


def test_view_rejects_bad_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sim", "view", "--embodiment", "human", "--seconds", "0", "--out", str(tmp_path)]) == 2
    assert "--seconds" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["sim", "view", "--embodiment", "human", "--out", str(blocker)]) == 2
    assert "not a directory" in capsys.readouterr().err


def test_contact_sheet_tiles_rows_and_mp4_pads_odd_sizes(tmp_path: Path) -> None:
    red = np.zeros((10, 20, 3), np.uint8)
    red[..., 0] = 255
    sheet = contact_sheet({"a": [red, red], "b": [red[:, :8]]}, captions=["t0", "t1"])
    assert sheet.shape == (2 * (14 + 10), 40, 3)
    assert sheet[14:24, :40, 0].min() == 255, "row a: two tiles under its label"
    assert sheet[38:48, :8, 0].min() == 255 and sheet[38:48, 8:].max() < 255, "row b: one narrow tile, padded"
    video = write_mp4(tmp_path / "odd.mp4", [red[:9, :15]] * 3, fps=10)
    frames = imageio.mimread(str(video))
    assert len(frames) == 3 and frames[0].shape == (10, 16, 3)


def test_scripted_motion_blends_positions_linearly_and_rotations_on_the_sphere() -> None:
    from human2locoman import geometry
    from human2locoman.sim.cli import blend_commands, keyframe_motion

    a, b = np.zeros(20), np.zeros(20)
    b[0:3] = [0.2, -0.4, 0.1]
    b[9:12] = [0.0, 0.0, 3.0]  # yaw close to pi: a naive rpy blend would leave the short arc
    a[9:12] = [0.0, 0.0, -3.0]
    b[18] = 1.8
    np.testing.assert_allclose(blend_commands(a, b, 0.0), a, atol=1e-12)
    half = blend_commands(a, b, 0.5)
    np.testing.assert_allclose(half[0:3], [0.1, -0.2, 0.05])
    assert half[18] == pytest.approx(0.9)
    assert abs(abs(half[11]) - np.pi) < 1e-6, "halfway between yaw 3 and -3 is yaw pi"
    quarter = geometry.rpy_to_matrix(blend_commands(a, b, 0.25)[9:12])
    assert geometry.rotation_angle(quarter, geometry.rpy_to_matrix(a[9:12])) == pytest.approx(0.25 * (2 * np.pi - 6))
    motion = keyframe_motion([a, b, a], seconds=2.0)
    np.testing.assert_allclose(motion(1.0), b, atol=1e-9)
    np.testing.assert_allclose(motion(5.0), a, atol=1e-9)


@pytest.mark.parametrize("mode", ["unimanual-right", "bimanual"])
def test_the_human_view_motion_lifts_and_releases_each_cube(mode: str) -> None:
    from human2locoman.sim.cameras import RenderConfig
    from human2locoman.sim.cli import human_motion, human_objects
    from human2locoman.sim.env import EnvConfig, H2LEnv

    tiny = RenderConfig(main=(16, 32), wrist=(16, 16), third_person=(16, 16))
    env = H2LEnv(EnvConfig(embodiment="human", mode=mode, render=tiny, objects=human_objects(mode)))
    env.reset(seed=0)
    motion = human_motion(env, seconds=1.5)
    cubes = [f"cube_{hand}" for hand in env.active_arms]
    start = {name: env.object_pose(name)[2] for name in cubes}
    highest = dict.fromkeys(cubes, 0.0)
    for k in range(45):
        env.step(motion(k / 30.0))
        for name in cubes:
            highest[name] = max(highest[name], env.object_pose(name)[2] - start[name])
    for name in cubes:
        assert highest[name] > 0.1, f"{name} was not lifted"
        assert env.object_pose(name)[2] == pytest.approx(start[name], abs=0.005), f"{name} was not put down"
    env.close()
