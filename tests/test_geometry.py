"""Property-based tests of SO(3)/SE(3): round trips, gimbal lock, angles at +-pi, slerp, 6D, poses."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from human2locoman import geometry as g

PROPERTY = settings(max_examples=60, deadline=None)

ATOL = 1e-9
angle = st.floats(-np.pi, np.pi, allow_nan=False)
free_pitch = st.floats(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, allow_nan=False)
coordinate = st.floats(-5.0, 5.0, allow_nan=False)
unit_interval = st.floats(0.0, 1.0, allow_nan=False)


@st.composite
def quaternions(draw: st.DrawFn) -> np.ndarray:
    """Unit quaternions, uniform enough: a normalised 4-vector of bounded non-tiny norm."""
    q = np.array([draw(st.floats(-1.0, 1.0, allow_nan=False)) for _ in range(4)])
    if np.linalg.norm(q) < 1e-2:
        q = np.array([1.0, 0.0, 0.0, 0.0])
    return q / np.linalg.norm(q)


@st.composite
def rotations(draw: st.DrawFn) -> np.ndarray:
    return g.quat_to_matrix(draw(quaternions()))


@st.composite
def poses(draw: st.DrawFn) -> np.ndarray:
    return g.make_pose(draw(rotations()), np.array([draw(coordinate) for _ in range(3)]))


def same_rotation(q1: np.ndarray, q2: np.ndarray, atol: float = 1e-7) -> bool:
    return bool(np.isclose(abs(np.dot(g.quat_normalize(q1), g.quat_normalize(q2))), 1.0, atol=atol))


@PROPERTY
@given(angle, free_pitch, angle)
def test_rpy_matrix_round_trip(roll: float, pitch: float, yaw: float) -> None:
    rpy = np.array([roll, pitch, yaw])
    matrix = g.rpy_to_matrix(rpy)
    assert g.is_rotation(matrix)
    back = g.matrix_to_rpy(matrix)
    np.testing.assert_allclose(g.rpy_to_matrix(back), matrix, atol=ATOL)
    np.testing.assert_allclose(g.wrap_angle(back - rpy), 0.0, atol=1e-6)
    assert np.all(np.abs(back) <= np.pi)


@PROPERTY
@given(angle, free_pitch, angle)
def test_rpy_convention_is_z_y_x(roll: float, pitch: float, yaw: float) -> None:
    expected = g.rot_z(yaw) @ g.rot_y(pitch) @ g.rot_x(roll)
    np.testing.assert_allclose(g.rpy_to_matrix([roll, pitch, yaw]), expected, atol=ATOL)
    x, y, z = (g.rpy_to_quat(v) for v in ([roll, 0, 0], [0, pitch, 0], [0, 0, yaw]))
    assert same_rotation(g.rpy_to_quat([roll, pitch, yaw]), g.quat_multiply(z, g.quat_multiply(y, x)))


@PROPERTY
@given(angle, angle, st.sampled_from([np.pi / 2, -np.pi / 2]))
def test_gimbal_lock(roll: float, yaw: float, pitch: float) -> None:
    matrix = g.rpy_to_matrix([roll, pitch, yaw])
    back = g.matrix_to_rpy(matrix)
    assert back[0] == 0.0
    assert np.isclose(back[1], pitch)
    np.testing.assert_allclose(g.rpy_to_matrix(back), matrix, atol=1e-7)


@PROPERTY
@given(angle, angle, st.floats(1e-9, 1e-3), st.sampled_from([1.0, -1.0]))
def test_near_gimbal_lock_keeps_full_precision(roll: float, yaw: float, gap: float, sign: float) -> None:
    matrix = g.rpy_to_matrix([roll, sign * (np.pi / 2 - gap), yaw])
    np.testing.assert_allclose(g.rpy_to_matrix(g.matrix_to_rpy(matrix)), matrix, atol=1e-12)


@PROPERTY
@given(rotations())
def test_matrix_rpy_round_trip_for_any_rotation(matrix: np.ndarray) -> None:
    np.testing.assert_allclose(g.rpy_to_matrix(g.matrix_to_rpy(matrix)), matrix, atol=1e-6)


def test_angles_at_plus_minus_pi() -> None:
    np.testing.assert_allclose(
        g.wrap_angle([np.pi, -np.pi, 3 * np.pi, 2 * np.pi, -3 * np.pi]), [-np.pi, -np.pi, -np.pi, 0, -np.pi]
    )
    for axis in range(3):
        plus, minus = np.zeros(3), np.zeros(3)
        plus[axis], minus[axis] = np.pi, -np.pi
        np.testing.assert_allclose(g.rpy_to_matrix(plus), g.rpy_to_matrix(minus), atol=ATOL)
        back = g.matrix_to_rpy(g.rpy_to_matrix(plus))
        np.testing.assert_allclose(g.rpy_to_matrix(back), g.rpy_to_matrix(plus), atol=ATOL)
        quat = g.rpy_to_quat(plus)
        assert np.isclose(abs(quat[1 + axis]), 1.0)


@PROPERTY
@given(st.floats(-50.0, 50.0, allow_nan=False))
def test_wrap_angle_range_and_equivalence(a: float) -> None:
    wrapped = float(g.wrap_angle(a))
    assert -np.pi <= wrapped < np.pi
    assert np.isclose(np.cos(wrapped), np.cos(a), atol=1e-9) and np.isclose(np.sin(wrapped), np.sin(a), atol=1e-9)


@PROPERTY
@given(quaternions())
def test_quaternion_matrix_round_trip(q: np.ndarray) -> None:
    matrix = g.quat_to_matrix(q)
    assert g.is_rotation(matrix)
    back = g.matrix_to_quat(matrix)
    assert back[0] >= 0.0
    assert np.isclose(np.linalg.norm(back), 1.0)
    assert same_rotation(back, q)
    np.testing.assert_allclose(g.quat_to_matrix(back), matrix, atol=1e-9)


@PROPERTY
@given(quaternions())
def test_half_turns_are_stable(q: np.ndarray) -> None:
    axis = q[1:] / max(np.linalg.norm(q[1:]), 1e-9) if np.linalg.norm(q[1:]) > 1e-3 else np.array([0.0, 0.0, 1.0])
    half_turn = g.axis_angle_to_matrix(np.pi * axis)
    assert g.is_rotation(half_turn)
    np.testing.assert_allclose(g.quat_to_matrix(g.matrix_to_quat(half_turn)), half_turn, atol=1e-9)
    assert np.isclose(np.linalg.norm(g.matrix_to_axis_angle(half_turn)), np.pi, atol=1e-7)


@PROPERTY
@given(quaternions(), quaternions())
def test_quaternion_product_matches_matrices(q1: np.ndarray, q2: np.ndarray) -> None:
    product = g.quat_to_matrix(g.quat_multiply(q1, q2))
    np.testing.assert_allclose(product, g.quat_to_matrix(q1) @ g.quat_to_matrix(q2), atol=1e-9)
    np.testing.assert_allclose(g.quat_to_matrix(g.quat_conjugate(q1)), g.quat_to_matrix(q1).T, atol=1e-9)


@PROPERTY
@given(quaternions(), quaternions())
def test_slerp_endpoints_and_midpoint(q0: np.ndarray, q1: np.ndarray) -> None:
    assert same_rotation(g.slerp(q0, q1, 0.0), q0)
    assert same_rotation(g.slerp(q0, q1, 1.0), q1)
    r0, r1 = g.quat_to_matrix(q0), g.quat_to_matrix(q1)
    mid = g.quat_to_matrix(g.slerp(q0, q1, 0.5))
    total = g.rotation_angle(r0, r1)
    assert np.isclose(g.rotation_angle(r0, mid), total / 2, atol=1e-6)
    assert np.isclose(g.rotation_angle(mid, r1), total / 2, atol=1e-6)
    if total < np.pi - 1e-3:  # at a half turn both arcs are equally short
        assert same_rotation(g.slerp(q0, -q1, 0.5), g.slerp(q0, q1, 0.5))


@PROPERTY
@given(quaternions(), quaternions(), unit_interval)
def test_slerp_moves_at_constant_rate(q0: np.ndarray, q1: np.ndarray, t: float) -> None:
    r0, r1 = g.quat_to_matrix(q0), g.quat_to_matrix(q1)
    point = g.quat_to_matrix(g.slerp(q0, q1, t))
    assert np.isclose(g.rotation_angle(r0, point), t * g.rotation_angle(r0, r1), atol=1e-6)


@PROPERTY
@given(rotations())
def test_rot6d_round_trip(matrix: np.ndarray) -> None:
    rot6d = g.matrix_to_rot6d(matrix)
    assert rot6d.shape == (6,)
    np.testing.assert_allclose(g.rot6d_to_matrix(rot6d), matrix, atol=1e-9)


@PROPERTY
@given(st.lists(st.floats(-3.0, 3.0, allow_nan=False), min_size=6, max_size=6))
def test_rot6d_of_any_input_is_a_rotation(values: list[float]) -> None:
    d = np.array(values)
    a1, a2 = d[:3], d[3:]
    if np.linalg.norm(a1) < 1e-2 or np.linalg.norm(np.cross(a1, a2)) < 1e-2:
        return
    matrix = g.rot6d_to_matrix(d)
    assert g.is_rotation(matrix)
    np.testing.assert_allclose(matrix[:, 0], a1 / np.linalg.norm(a1), atol=1e-9)


@PROPERTY
@given(st.lists(st.floats(-3.0, 3.0, allow_nan=False), min_size=3, max_size=3))
def test_axis_angle_round_trip(values: list[float]) -> None:
    rotvec = np.array(values)
    matrix = g.axis_angle_to_matrix(rotvec)
    assert g.is_rotation(matrix)
    np.testing.assert_allclose(g.axis_angle_to_matrix(g.matrix_to_axis_angle(matrix)), matrix, atol=1e-9)
    if np.linalg.norm(rotvec) < np.pi - 1e-3:
        np.testing.assert_allclose(g.matrix_to_axis_angle(matrix), rotvec, atol=1e-7)


@PROPERTY
@given(rotations(), st.lists(st.floats(-3.0, 3.0, allow_nan=False), min_size=3, max_size=3))
def test_orientation_error_is_sin_angle_times_axis(current: np.ndarray, values: list[float]) -> None:
    rotvec = np.array(values)
    angle = np.linalg.norm(rotvec)
    target = g.axis_angle_to_matrix(rotvec) @ current
    error = g.orientation_error(target, current)
    expected = rotvec * (np.sin(angle) / angle if angle > 1e-12 else 1.0)
    np.testing.assert_allclose(error, expected, atol=1e-9)
    np.testing.assert_allclose(g.orientation_error(current, target), -expected, atol=1e-9)
    small = g.axis_angle_to_matrix(1e-4 * rotvec) @ current
    np.testing.assert_allclose(g.orientation_error(small, current), 1e-4 * rotvec, atol=1e-10)
    batch = g.orientation_error(np.stack([target, current]), np.stack([current, current]))
    np.testing.assert_allclose(batch, [expected, np.zeros(3)], atol=1e-9)


@PROPERTY
@given(poses(), poses(), poses())
def test_pose_inverse_and_compose(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> None:
    assert g.is_pose(a)
    np.testing.assert_allclose(g.pose_compose(a, g.pose_inverse(a)), np.eye(4), atol=1e-9)
    np.testing.assert_allclose(g.pose_compose(g.pose_inverse(a), a), np.eye(4), atol=1e-9)
    np.testing.assert_allclose(
        g.pose_compose(g.pose_compose(a, b), c), g.pose_compose(a, g.pose_compose(b, c)), atol=1e-9
    )
    np.testing.assert_allclose(
        g.pose_inverse(g.pose_compose(a, b)), g.pose_compose(g.pose_inverse(b), g.pose_inverse(a)), atol=1e-9
    )
    points = np.array([[0.1, -0.2, 0.3], [1.0, 2.0, -1.5]])
    np.testing.assert_allclose(
        g.transform_points(g.pose_compose(a, b), points),
        g.transform_points(a, g.transform_points(b, points)),
        atol=1e-9,
    )


@PROPERTY
@given(poses())
def test_xyzrpy_pose_round_trip(pose: np.ndarray) -> None:
    np.testing.assert_allclose(g.xyzrpy_to_pose(g.pose_to_xyzrpy(pose)), pose, atol=1e-6)


def test_batched_shapes_and_validity_checks() -> None:
    rng = np.random.default_rng(0)
    rpy = rng.uniform(-np.pi, np.pi, size=(4, 5, 3))
    matrices = g.rpy_to_matrix(rpy)
    assert matrices.shape == (4, 5, 3, 3)
    assert g.matrix_to_quat(matrices).shape == (4, 5, 4)
    assert g.matrix_to_rot6d(matrices).shape == (4, 5, 6)
    assert g.slerp(g.matrix_to_quat(matrices), g.matrix_to_quat(matrices[::-1]), np.full((4, 5), 0.3)).shape == (
        4,
        5,
        4,
    )
    assert g.is_rotation(matrices)
    assert not g.is_rotation(matrices * 1.01)
    assert not g.is_rotation(-np.eye(3))
    assert not g.is_pose(np.full((4, 4), np.nan))


def test_tilt_is_the_angle_between_the_body_and_world_z_axes() -> None:
    assert g.tilt(np.eye(3)) == pytest.approx(0.0)
    assert g.tilt(g.rot_x(0.3) @ g.rot_z(1.1)) == pytest.approx(0.3)
    assert g.tilt(g.rot_z(0.7) @ g.rot_y(-2.5)) == pytest.approx(2.5)
    assert g.tilt(np.stack([np.eye(3), g.rot_x(np.pi)])) == pytest.approx([0.0, np.pi])
