"""Shared fixtures. MuJoCo renders offscreen in every test process."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from collections.abc import Callable
from pathlib import Path

import pytest

TinyDataset = Callable[..., Path]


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
