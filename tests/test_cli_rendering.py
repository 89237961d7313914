"""``h2l`` picks offscreen EGL rendering when there is no display, and never overrides the user's choice."""

from __future__ import annotations

import os

import pytest

from human2locoman.cli import default_rendering


@pytest.mark.parametrize(
    ("env", "expected"),
    [
        ({}, "egl"),
        ({"DISPLAY": ":0"}, None),
        ({"WAYLAND_DISPLAY": "wayland-0"}, None),
        ({"MUJOCO_GL": "osmesa"}, "osmesa"),
        ({"DISPLAY": ":0", "MUJOCO_GL": "egl"}, "egl"),
    ],
)
def test_headless_default_and_explicit_choice(monkeypatch: pytest.MonkeyPatch, env: dict, expected: str | None) -> None:
    for key in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL"):
        monkeypatch.delenv(key, raising=False)
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    default_rendering()
    assert os.environ.get("MUJOCO_GL") == expected
