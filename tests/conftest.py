"""Shared fixtures. MuJoCo renders offscreen in every test process."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

# torchvision imports triton; importing it after Mesa's LLVM-based EGL context exists crashed the process,
# so every test process imports it before any test renders (whatever order the tests run in).
import torchvision  # noqa: F401

TinyDataset = Callable[..., Path]
OfficialEpisode = Callable[..., dict[str, np.ndarray]]
ARMS = {"unimanual-right": (0,), "unimanual-left": (1,), "bimanual": (0, 1)}


@pytest.fixture
def tiny_dataset(tmp_path: Path) -> TinyDataset:
    """A factory writing synthetic episodes into ``tmp_path``; returns the directory.

    ``tiny_dataset("locoman_unimanual_right", episodes=2, length=12, image_size=(24, 64), compress=True,
    seed=0, name=None)`` writes ``episode_0..`` into ``tmp_path / (name or embodiment)``.
    """
    from human2locoman.data.synthetic import write_dataset

    def make(
        embodiment: str = "locoman_unimanual_right",
        *,
        episodes: int = 2,
        length: int = 12,
        image_size: tuple[int, int] = (24, 64),
        compress: bool = True,
        seed: int = 0,
        name: str | None = None,
    ) -> Path:
        directory = tmp_path / (name or embodiment)
        write_dataset(directory, embodiment, episodes, length, image_size=image_size, compress=compress, seed=seed)
        return directory

    return make


def reference_masks(body: str, mode: str, wrist_camera: bool) -> dict[str, np.ndarray]:
    """The ``masks/`` group as the reference recorders build it (written out here, not taken from the registry)."""
    arms = ARMS[mode]
    active_6 = np.zeros(12, dtype=bool)
    active_1 = np.zeros(2, dtype=bool)
    for arm in arms:
        active_6[6 * arm : 6 * arm + 6] = True
        active_1[arm] = True
    human = body == "human"
    act_body = np.ones(6, dtype=bool) if human else np.array([False] * 3 + [mode != "bimanual"] * 3)
    return {
        "img_main": np.array([True]),
        "img_wrist": active_1.copy() if wrist_camera else np.zeros(2, dtype=bool),
        "proprio_body": np.ones(6, dtype=bool),
        "proprio_eef": active_6.copy() if human else np.ones(12, dtype=bool),
        "proprio_gripper": active_1.copy() if human else np.ones(2, dtype=bool),
        "proprio_other": active_1.copy() if human else np.ones(2, dtype=bool),
        "act_body": act_body,
        "act_eef": active_6,
        "act_gripper": active_1,
    }


def smooth_frames(rng: np.random.Generator, length: int, height: int, width: int) -> np.ndarray:
    """``(T, H, W, 3)`` uint8: a random colour per frame plus a horizontal ramp (JPEG-friendly)."""
    ramp = np.linspace(0.0, 60.0, width)[None, None, :, None]
    colour = rng.uniform(40, 180, size=(length, 1, 1, 3))
    return np.broadcast_to(colour + ramp, (length, height, width, 3)).astype(np.uint8)


@pytest.fixture
def official_episode() -> OfficialEpisode:
    """A factory writing a file laid out as the reference tools write it; returns the arrays it wrote.

    ``official_episode(path, body="locoman", mode="unimanual-right", jpeg=None | "vlen" | "padded",
    legacy_relative=False, embodiment_attr=True, wrist="frames" | "empty" | "missing", length=5)``: no
    ``mode``, ``fps`` or ``h2l_*`` attributes, float32 proprioception, ``delta_*`` actions, the
    ``proprio_other`` mask, an empty wrist stored as the reference does (``(0,)`` float64).
    """
    import cv2
    import h5py

    def write(
        path: Path,
        *,
        body: str = "locoman",
        mode: str = "unimanual-right",
        jpeg: str | None = None,
        legacy_relative: bool = False,
        embodiment_attr: bool = True,
        wrist: str = "frames",
        length: int = 5,
    ) -> dict[str, np.ndarray]:
        rng = np.random.default_rng(0)
        arrays = {
            "main": smooth_frames(rng, length, 16, 48),
            "wrist": smooth_frames(rng, length, 16, 24),
            "body": rng.normal(size=(length, 6)),
            "eef": rng.normal(size=(length, 12)),
            "eef_to_body": rng.normal(size=(length, 12)),
            "gripper": rng.uniform(0.01, 1.8, size=(length, 2)),
        }
        with h5py.File(path, "w") as f:
            if embodiment_attr:
                f.attrs["embodiment"] = body
            if jpeg:
                f.attrs["compress"] = True
            for view in ["main"] + (["wrist"] if wrist == "frames" else []):
                key = f"observations/images/{view}"
                if jpeg is None:
                    f.create_dataset(key, data=arrays[view])
                    continue
                encoded = [
                    cv2.imencode(".jpg", im)[1].reshape(-1)
                    for im in arrays[view]  # RGB in, as the official tools
                ]
                if jpeg == "vlen":
                    dataset = f.create_dataset(key, shape=(length,), dtype=h5py.vlen_dtype(np.uint8))
                    for t, data in enumerate(encoded):
                        dataset[t] = data
                else:
                    padded = np.zeros((length, max(len(e) for e in encoded) + 7), dtype=np.uint8)
                    for t, data in enumerate(encoded):
                        padded[t, : len(data)] = data
                    f.create_dataset(key, data=padded)
            if wrist == "empty":
                f.create_dataset("observations/images/wrist", data=np.zeros(0))
            relative = "relative" if legacy_relative else "eef_to_body"
            for name, key in (("body", "body"), ("eef", "eef"), ("eef_to_body", relative), ("gripper", "gripper")):
                f.create_dataset(f"observations/proprioceptions/{key}", data=arrays[name].astype(np.float32))
            other = ("right_hand_joints", "left_hand_joints") if body == "human" else ("joint_pos", "joint_vel")
            for name in other:
                arrays[name] = rng.normal(size=(length, 75 if body == "human" else 18))
                f.create_dataset(f"observations/proprioceptions/other/{name}", data=arrays[name])
            shift = 0 if body == "human" else -1
            for name in ("body", "eef", "gripper"):
                f.create_dataset(f"actions/{name}", data=np.roll(arrays[name], shift, axis=0))
                f.create_dataset(f"actions/delta_{name}", data=np.diff(arrays[name], axis=0, prepend=arrays[name][:1]))
            if body == "locoman":
                f.create_dataset("actions/eef_to_body", data=np.roll(arrays["eef_to_body"], -1, axis=0))
            for name, mask in reference_masks(body, mode, wrist == "frames").items():
                f.create_dataset(f"masks/{name}", data=mask)
        return arrays

    return write
