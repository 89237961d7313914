"""Prioritized kinematics, the contact-force QP and the target smoother on small hand-made problems."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from human2locoman import geometry
from human2locoman.control.config import ControllerConfig, SafetyConfig, SmoothingConfig
from human2locoman.control.kinematics import Task, manipulability, prioritized_solve
from human2locoman.control.qp import ContactForceQP
from human2locoman.control.smoothing import step_command, step_position, step_rotation
from human2locoman.errors import ConfigError


@pytest.mark.parametrize(("rows", "damping", "tolerance"), [(3, 1e-9, 1e-7), (4, 1e-3, 1e-5)])
def test_higher_priority_task_wins_and_lower_uses_the_null_space(rows: int, damping: float, tolerance: float) -> None:
    rng = np.random.default_rng(0)
    first = Task(rng.normal(size=(2, 5)), np.array([0.3, -0.2]), np.array([1.0, 0.5]))
    second = Task(rng.normal(size=(rows, 5)), rng.normal(size=rows), np.zeros(rows))
    delta, qdot = prioritized_solve([first, second], 5, damping=damping)
    np.testing.assert_allclose(first.jacobian @ delta, first.error, atol=tolerance)
    np.testing.assert_allclose(first.jacobian @ qdot, first.velocity, atol=tolerance)
    alone, _ = prioritized_solve([first], 5, damping=damping)
    np.testing.assert_allclose(first.jacobian @ delta, first.jacobian @ alone, atol=1e-9)
    residual_with = np.linalg.norm(second.jacobian @ delta - second.error)
    residual_without = np.linalg.norm(second.jacobian @ alone - second.error)
    assert residual_with < residual_without


def test_manipulability_index() -> None:
    jacobian = np.diag([2.0, 0.5, 1.0])
    assert manipulability(jacobian) == pytest.approx(1.0)
    assert manipulability(np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 1.0]])) == pytest.approx(0.0)


def _standing_problem(mass: float = 10.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A point-mass base (6 dofs) on four vertical contacts: M_b, h_b, J_cb, qdd = 0."""
    mass_base = np.zeros((6, 6))
    mass_base[:3, :3] = mass * np.eye(3)
    mass_base[3:, 3:] = 0.1 * np.eye(3)
    bias = np.array([0.0, 0.0, mass * 9.81, 0.0, 0.0, 0.0])
    feet = np.array([[0.2, 0.1, -0.3], [0.2, -0.1, -0.3], [-0.2, 0.1, -0.3], [-0.2, -0.1, -0.3]])
    jacobian = np.zeros((12, 6))
    for i, foot in enumerate(feet):
        jacobian[3 * i : 3 * i + 3, :3] = np.eye(3)
        jacobian[3 * i : 3 * i + 3, 3:] = -geometry.skew(foot)
    return mass_base, bias, jacobian, np.zeros(6)


def test_qp_supports_the_weight_inside_the_friction_pyramids() -> None:
    mass_base, bias, jacobian, qdd = _standing_problem()
    qp = ContactForceQP(friction=0.6, f_min=1.0, f_max=150.0, accel_weight=10.0, force_weight=1e-3)
    solution = qp.solve(mass_base, bias, jacobian, qdd)
    forces = solution.forces
    assert forces.shape == (4, 3)
    assert forces[:, 2].sum() == pytest.approx(10.0 * 9.81, rel=0.01)
    assert np.all(np.abs(forces[:, :2]) <= 0.6 * forces[:, 2:3] + 1e-9)
    assert np.all(forces[:, 2] >= 1.0 - 1e-9)
    dynamics = mass_base @ (qdd + solution.base_correction) + bias - jacobian.T @ forces.reshape(-1)
    np.testing.assert_allclose(dynamics, 0.0, atol=1e-8)
    assert np.abs(solution.base_correction).max() < 0.05


def test_qp_trades_unreachable_acceleration_for_a_base_correction() -> None:
    mass_base, bias, jacobian, _ = _standing_problem()
    qdd = np.array([20.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    qp = ContactForceQP(friction=0.6, f_min=1.0, f_max=150.0, accel_weight=10.0, force_weight=1e-3)
    solution = qp.solve(mass_base, bias, jacobian, qdd)
    forces = solution.forces
    assert np.all(np.abs(forces[:, 0]) <= 0.6 * forces[:, 2] + 1e-9)
    assert solution.base_correction[0] < -5.0
    achieved = qdd[0] + solution.base_correction[0]
    assert achieved * 10.0 == pytest.approx(forces[:, 0].sum(), rel=1e-6)


def test_position_and_rotation_steps_are_bounded_and_reach_the_goal() -> None:
    out = step_position(np.zeros(3), np.array([1.0, 0.0, 0.0]), 0.1)
    np.testing.assert_allclose(out, [0.1, 0.0, 0.0])
    np.testing.assert_allclose(step_position(np.zeros(3), np.array([0.05, 0.0, 0.0]), 0.1), [0.05, 0.0, 0.0])
    start, goal = np.zeros(3), np.array([0.0, 0.0, 1.0])
    mid = step_rotation(start, goal, 0.25)
    assert mid[2] == pytest.approx(0.25)
    np.testing.assert_allclose(step_rotation(mid, goal, 1.0), goal)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(-1.0, 1.0), min_size=20, max_size=20),
    st.lists(st.floats(-1.0, 1.0), min_size=20, max_size=20),
)
def test_command_smoothing_respects_every_speed_bound(current: list[float], goal: list[float]) -> None:
    config = SmoothingConfig(max_linear_speed=0.3, max_angular_speed=1.0, max_gripper_speed=6.0)
    a, b = np.array(current), np.array(goal)
    dt = 0.005
    out = step_command(a, b, dt, config)
    for start in (0, 6, 12):
        assert np.linalg.norm(out[start : start + 3] - a[start : start + 3]) <= 0.3 * dt + 1e-9
        angle = geometry.rotation_angle(
            geometry.rpy_to_matrix(a[start + 3 : start + 6]), geometry.rpy_to_matrix(out[start + 3 : start + 6])
        )
        assert angle <= 1.0 * dt + 1e-6
    assert np.all(np.abs(out[18:] - a[18:]) <= 6.0 * dt + 1e-12)


def test_configs_reject_bad_values() -> None:
    with pytest.raises(ConfigError, match="decimation"):
        ControllerConfig(decimation=0)
    with pytest.raises(ConfigError, match="friction"):
        ControllerConfig(friction=-1.0)
    with pytest.raises(ConfigError, match="knee_clearance"):
        SafetyConfig(knee_clearance=-0.1)
    with pytest.raises(ConfigError, match="max_linear_speed"):
        SmoothingConfig(max_linear_speed=0.0)
