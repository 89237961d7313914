"""The validator (one test per kind of fault, every fault reported) and the ``h2l data`` commands."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np
import pytest

from human2locoman.cli import main
from human2locoman.data import schema
from human2locoman.data.episode import write_episode
from human2locoman.data.synthetic import make_episode
from human2locoman.data.validate import Problem, check_episode, check_path, summarize
from human2locoman.embodiments import default_registry
from human2locoman.errors import DataError

LENGTH = 8


def clean_file(
    directory: Path, name: str = "locoman_unimanual_right", *, compress: bool = True, index: int = 0
) -> Path:
    episode = make_episode(name, LENGTH, image_size=(16, 32), seed=index)
    return write_episode(directory / schema.episode_name(index), episode, compress=compress)


def corrupt(path: Path, edit: Callable[[h5py.File], None]) -> Path:
    with h5py.File(path, "r+") as f:
        edit(f)
    return path


def replace(f: h5py.File, key: str, data: np.ndarray) -> None:
    del f[key]
    f.create_dataset(key, data=data)


def only_problem(path: Path) -> Problem:
    problems = check_episode(path)
    assert len(problems) == 1, [str(p) for p in problems]
    return problems[0]


@pytest.mark.parametrize("compress", [True, False], ids=["jpeg", "raw"])
@pytest.mark.parametrize("name", default_registry().names())
def test_clean_files_pass(tmp_path: Path, name: str, compress: bool) -> None:
    assert check_episode(clean_file(tmp_path, name, compress=compress)) == []


def test_official_layout_passes(tmp_path: Path) -> None:
    def to_official(f: h5py.File) -> None:
        for attr in ("mode", "fps", "h2l_format_version", "embodiment", "task", "operator", "seed"):
            del f.attrs[attr]
        f.move(schema.PROPRIO_KEYS["eef_to_body"], schema.LEGACY_PROPRIO_KEYS["eef_to_body"])
        replace(f, schema.PROPRIO_KEYS["body"], np.zeros((LENGTH, 6), dtype=np.float32))

    assert check_episode(corrupt(clean_file(tmp_path), to_official)) == []


@pytest.mark.parametrize(
    ("body", "mode", "jpeg", "wrist"),
    [
        ("locoman", "unimanual-left", "padded", "frames"),
        ("locoman", "bimanual", None, "empty"),
        ("human", "unimanual-right", "vlen", "empty"),
        ("human", "bimanual", None, "missing"),
    ],
)
def test_reference_tool_files_pass(
    tmp_path: Path, official_episode, body: str, mode: str, jpeg: str | None, wrist: str
) -> None:
    path = tmp_path / "episode_1.hdf5"
    official_episode(path, body=body, mode=mode, jpeg=jpeg, wrist=wrist, legacy_relative=True, embodiment_attr=False)
    if body == "human":
        with h5py.File(path, "r+") as f:
            f.attrs["embodiment"] = "human"
    assert check_episode(path) == []


def test_unimanual_robot_file_without_wrist_camera(tmp_path: Path, official_episode) -> None:
    path = tmp_path / "episode_1.hdf5"
    official_episode(path, body="locoman", mode="unimanual-right", wrist="empty")
    assert [p.key for p in check_episode(path)] == ["observations/images/wrist", "masks/img_wrist"]


def test_missing_key(tmp_path: Path) -> None:
    problem = only_problem(corrupt(clean_file(tmp_path), lambda f: f.__delitem__("actions/eef")))
    assert (problem.key, problem.message) == ("actions/eef", "missing")


def test_wrong_shape(tmp_path: Path) -> None:
    path = corrupt(clean_file(tmp_path), lambda f: replace(f, schema.PROPRIO_KEYS["gripper"], np.zeros((LENGTH, 3))))
    problem = only_problem(path)
    assert problem.key == schema.PROPRIO_KEYS["gripper"]
    assert problem.message == f"shape ({LENGTH}, 3), expected (T, 2)"


def test_wrong_dtype(tmp_path: Path) -> None:
    path = corrupt(clean_file(tmp_path), lambda f: replace(f, "actions/body", np.zeros((LENGTH, 6), dtype=np.int32)))
    assert str(only_problem(path)) == f"{path}:actions/body: dtype int32, expected a float dtype"


def test_wrong_image_dtype(tmp_path: Path) -> None:
    frames = np.zeros((LENGTH, 16, 32, 3), dtype=np.float32)
    path = corrupt(clean_file(tmp_path, compress=False), lambda f: replace(f, schema.IMAGE_KEYS["main"], frames))
    assert only_problem(path).message == "dtype float32, expected uint8"


def test_length_mismatch(tmp_path: Path) -> None:
    path = corrupt(clean_file(tmp_path), lambda f: replace(f, "actions/gripper", np.zeros((LENGTH - 1, 2))))
    problem = only_problem(path)
    assert problem.key == "actions/gripper"
    assert problem.message == f"length {LENGTH - 1}, but the episode has {LENGTH} frames"


def test_nan(tmp_path: Path) -> None:
    def add_nan(f: h5py.File) -> None:
        f[schema.PROPRIO_KEYS["eef"]][3, 2] = np.nan

    problem = only_problem(corrupt(clean_file(tmp_path), add_nan))
    assert problem.key == schema.PROPRIO_KEYS["eef"]
    assert problem.message == f"contains NaN at frame 3 (1 of {LENGTH})"


def test_inf(tmp_path: Path) -> None:
    def add_inf(f: h5py.File) -> None:
        f["observations/proprioceptions/other/joint_vel"][1:3, 0] = -np.inf

    problem = only_problem(corrupt(clean_file(tmp_path), add_inf))
    assert problem.message == f"contains Inf at frames 1, 2 (2 of {LENGTH})"


def test_contradicting_mask(tmp_path: Path) -> None:
    path = corrupt(clean_file(tmp_path), lambda f: replace(f, "masks/act_body", np.ones(6, dtype=bool)))
    problem = only_problem(path)
    assert problem.key == "masks/act_body"
    assert problem.message == "contradicts locoman_unimanual_right: expected [0 0 0 1 1 1], found [1 1 1 1 1 1]"


def test_mask_against_mode_attribute(tmp_path: Path) -> None:
    path = corrupt(clean_file(tmp_path, "human_unimanual_left"), lambda f: f.attrs.__setitem__("mode", "bimanual"))
    keys = {p.key for p in check_episode(path)}
    assert {"masks/act_eef", "masks/act_gripper", "masks/proprio_eef", "masks/proprio_gripper"} <= keys


def test_wrong_mask_shape_and_dtype(tmp_path: Path) -> None:
    path = corrupt(clean_file(tmp_path), lambda f: replace(f, "masks/img_wrist", np.ones(3, dtype=np.int64)))
    messages = sorted(p.message for p in check_episode(path))
    assert messages == ["dtype int64, expected bool", "shape (3,), expected (2,)"]


def test_truncated_file(tmp_path: Path) -> None:
    path = clean_file(tmp_path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    problem = only_problem(path)
    assert problem.key == ""
    assert problem.message.startswith("unreadable or truncated HDF5 file")


def test_garbage_bytes(tmp_path: Path) -> None:
    path = tmp_path / "episode_0.hdf5"
    path.write_bytes(np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8).tobytes())
    assert str(only_problem(path)) == f"{path}: not an HDF5 file"


def test_undecodable_jpeg_frame(tmp_path: Path) -> None:
    def break_frames(f: h5py.File) -> None:
        f[schema.IMAGE_KEYS["wrist"]][2] = np.frombuffer(b"\xff\xd8 definitely not a jpeg", dtype=np.uint8)
        f[schema.IMAGE_KEYS["wrist"]][5] = np.zeros(0, dtype=np.uint8)

    problem = only_problem(corrupt(clean_file(tmp_path), break_frames))
    assert problem.key == schema.IMAGE_KEYS["wrist"]
    assert problem.message == f"undecodable JPEG at frames 2, 5 (2 of {LENGTH})"


def test_bad_attributes(tmp_path: Path) -> None:
    def bad(f: h5py.File) -> None:
        f.attrs["fps"] = -5.0
        f.attrs["h2l_format_version"] = 99
        f.attrs["mode"] = "sideways"

    keys = sorted(p.key for p in check_episode(corrupt(clean_file(tmp_path), bad)))
    assert keys == ["@fps", "@h2l_format_version", "@mode"]
    path = corrupt(clean_file(tmp_path, index=1), lambda f: f.attrs.__setitem__("embodiment", "cat"))
    assert "@embodiment" in {p.key for p in check_episode(path)}


def test_compress_attribute_must_match_the_frames(tmp_path: Path) -> None:
    path = corrupt(clean_file(tmp_path), lambda f: f.attrs.__delitem__("compress"))
    assert [p.key for p in check_episode(path)] == ["@compress", "@compress"]


def test_reports_every_fault_not_only_the_first(tmp_path: Path) -> None:
    def many(f: h5py.File) -> None:
        del f["actions/eef"]
        f[schema.PROPRIO_KEYS["body"]][0, 0] = np.nan
        replace(f, "masks/act_gripper", np.array([True, True]))
        f[schema.IMAGE_KEYS["main"]][1] = np.zeros(3, dtype=np.uint8)

    keys = {p.key for p in check_episode(corrupt(clean_file(tmp_path), many))}
    assert keys == {"actions/eef", schema.PROPRIO_KEYS["body"], "masks/act_gripper", schema.IMAGE_KEYS["main"]}


def test_check_path_walks_a_directory(tmp_path: Path) -> None:
    for i in range(3):
        clean_file(tmp_path, index=i)
    (tmp_path / ".episode_3.hdf5.tmp-77").write_bytes(b"partial")
    (tmp_path / "notes.txt").write_text("ignored")
    assert check_path(tmp_path) == []
    corrupt(tmp_path / "episode_2.hdf5", lambda f: f.__delitem__("masks/img_main"))
    assert [str(p) for p in check_path(tmp_path)] == [f"{tmp_path / 'episode_2.hdf5'}:masks/img_main: missing"]
    empty = tmp_path / "empty"
    empty.mkdir()
    assert [p.message for p in check_path(empty)] == ["no episode_*.hdf5 files in this directory"]
    with pytest.raises(DataError, match="no such file or directory"):
        check_path(tmp_path / "absent")


def test_summarize(tmp_path: Path) -> None:
    clean_file(tmp_path, "locoman_unimanual_right", index=0)
    clean_file(tmp_path, "locoman_bimanual", index=1, compress=False)
    summary = summarize(tmp_path)
    assert (summary.episodes, summary.frames) == (2, 2 * LENGTH)
    assert summary.duration_s == pytest.approx(2 * LENGTH / 60.0)
    assert summary.embodiments == {"locoman_unimanual_right": 1, "locoman_bimanual": 1}
    assert summary.modes == {"unimanual-right": 1, "bimanual": 1}
    assert summary.image_sizes == {"main": {"16x32": 2}, "wrist": {"16x16": 1}}
    assert summary.compressed == {True: 1, False: 1}


def test_cli_check_exit_codes_and_lines(tmp_path: Path, capsys) -> None:
    good = tmp_path / "good"
    clean_file(good, index=0)
    clean_file(good, index=1)
    assert main(["data", "check", str(good)]) == 0
    assert capsys.readouterr().out == "2 episodes, 0 problems\n"
    bad = tmp_path / "bad"
    path = corrupt(clean_file(bad), lambda f: f.__delitem__("actions/body"))
    (bad / "episode_1.hdf5").write_bytes(b"junk")
    assert main(["data", "check", str(good), str(bad)]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines == [
        f"{path}:actions/body: missing",
        f"{bad / 'episode_1.hdf5'}: not an HDF5 file",
        "4 episodes, 2 problems",
    ]


def test_cli_errors_are_one_line(tmp_path: Path, capsys) -> None:
    assert main(["data", "check", str(tmp_path / "absent")]) == DataError.exit_code
    err = capsys.readouterr().err
    assert err == f"h2l: error: {tmp_path / 'absent'}: no such file or directory\n"
    assert main(["data", "info", str(tmp_path)]) == DataError.exit_code
    assert capsys.readouterr().err == f"h2l: error: {tmp_path}: no episode_*.hdf5 files in this directory\n"
    (tmp_path / "episode_0.hdf5").write_bytes(b"junk")
    assert main(["data", "info", str(tmp_path)]) != 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "episode_0.hdf5: not a readable HDF5 file" in err


def test_cli_info_and_synth(tmp_path: Path, capsys) -> None:
    human, robot = tmp_path / "human", tmp_path / "robot"
    args = ["--episodes", "2", "--length", "6", "--image-size", "16x32"]
    assert main(["data", "synth", str(human), "--embodiment", "human_bimanual", *args]) == 0
    assert main(["data", "synth", str(robot), "--embodiment", "locoman_unimanual_left", "--raw", *args]) == 0
    capsys.readouterr()
    assert main(["data", "info", str(human), str(robot)]) == 0
    out = capsys.readouterr().out
    assert "  embodiments: human_bimanual\n" in out
    assert "  images:      main 16x32; wrist 16x16\n" in out
    assert "  compressed:  no\n" in out and "  compressed:  yes\n" in out
    assert out.endswith("total: 4 episodes, 24 frames, 0.4 s\n")
    assert main(["data", "synth", str(robot), "--embodiment", "nobody", *args]) == 2
    assert "unknown embodiment 'nobody'" in capsys.readouterr().err
