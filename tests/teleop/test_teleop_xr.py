"""Frame conversions with hand-built poses, and XRFrame validation."""

from __future__ import annotations

import numpy as np
import pytest

from human2locoman import geometry
from human2locoman.errors import MessageError
from human2locoman.teleop.sources.scripted import ScriptedOperator
from human2locoman.teleop.xr import (
    UnifiedFrame,
    XRFrame,
    yup_points_to_zup,
    yup_pose_to_zup,
    zup_points_to_yup,
    zup_pose_to_yup,
)


def test_webxr_identity_head_looks_along_x_in_zup() -> None:
    assert np.allclose(yup_pose_to_zup(np.eye(4)), np.eye(4))


def test_head_turned_left_in_webxr_looks_along_plus_y() -> None:
    turned_left = geometry.make_pose(geometry.rot_y(np.pi / 2), [0.0, 1.6, 0.0])
    head = yup_pose_to_zup(turned_left)
    assert np.allclose(head[:3, 0], [0.0, 1.0, 0.0])
    assert np.allclose(head[:3, 2], [0.0, 0.0, 1.0])
    assert np.allclose(head[:3, 3], [0.0, 0.0, 1.6])


def test_points_forward_right_up() -> None:
    points = np.array([[0.0, 1.6, -1.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    assert np.allclose(yup_points_to_zup(points), [[1.0, 0.0, 1.6], [0.0, -1.0, 0.0], [0.0, 0.0, 2.0]])


def test_pose_and_point_conversions_agree_and_invert() -> None:
    rng = np.random.default_rng(0)
    pose = geometry.xyzrpy_to_pose(rng.normal(size=6))
    zup = yup_pose_to_zup(pose)
    assert np.allclose(zup[:3, 3], yup_points_to_zup(pose[:3, 3]))
    assert np.allclose(zup_pose_to_yup(zup), pose)
    assert np.allclose(zup_points_to_yup(yup_points_to_zup(pose[:3, :3])), pose[:3, :3])


def test_unified_frame_removes_heading_and_position_only() -> None:
    head = geometry.make_pose(geometry.rpy_to_matrix([0.1, 0.2, 0.7]), [1.0, -2.0, 1.6])
    frame = ScriptedOperator().frame(0.0)
    frame = XRFrame(
        time=0.0,
        head=head,
        right_wrist=frame.right_wrist,
        left_wrist=frame.left_wrist,
        right_landmarks=frame.right_landmarks,
        left_landmarks=frame.left_landmarks,
    )
    unified = UnifiedFrame.from_head(head).apply(frame)
    assert np.allclose(unified.head[:3, 3], 0.0)
    rpy = geometry.matrix_to_rpy(unified.head[:3, :3])
    assert np.isclose(rpy[2], 0.0, atol=1e-9)
    assert np.isclose(unified.head[2, 0], head[2, 0])
    distance = np.linalg.norm(frame.right_wrist[:3, 3] - frame.head[:3, 3])
    assert np.isclose(np.linalg.norm(unified.right_wrist[:3, 3]), distance)
    assert np.isclose(unified.pinch_distance("right"), frame.pinch_distance("right"))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("head", np.full((4, 4), np.nan)),
        ("right_wrist", np.eye(3)),
        ("left_landmarks", np.zeros((24, 3))),
        ("left_wrist", np.zeros((4, 4))),
    ],
)
def test_malformed_frames_are_rejected(field: str, value: np.ndarray) -> None:
    good = ScriptedOperator().frame(0.0)
    kwargs = {
        name: getattr(good, name) for name in ("head", "right_wrist", "left_wrist", "right_landmarks", "left_landmarks")
    }
    kwargs[field] = value
    with pytest.raises(MessageError, match=field):
        XRFrame(time=0.0, **kwargs)
