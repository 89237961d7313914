"""Contact-force QP of the whole-body controller (solved with qpsolvers + quadprog).

Decision variables ``x = [delta (6) | f (3 nc)]``: the correction of the desired floating-base acceleration
and the world-frame contact forces. The floating-base rows of the equations of motion are enforced exactly,

    M_b (qdd_cmd + S^T delta) + h_b = J_cb^T f,

each force lies in a friction pyramid ``|f_x|, |f_y| <= mu f_z`` with ``f_min <= f_z <= f_max``, and the
cost ``delta^T W_a delta + f^T W_f f`` trades base-wrench tracking against force regularisation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from qpsolvers import solve_qp

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ContactSolution:
    """``base_correction (6,)`` and ``forces (nc, 3)`` (world frame, acting on the robot)."""

    base_correction: Array
    forces: Array


def _pyramid(n_contacts: int, friction: float, f_min: float, f_max: float) -> tuple[Array, Array]:
    """Inequalities ``G f <= h`` of ``n_contacts`` friction pyramids, ``G (6 nc, 3 nc)``."""
    block = np.array(
        [
            [1.0, 0.0, -friction],
            [-1.0, 0.0, -friction],
            [0.0, 1.0, -friction],
            [0.0, -1.0, -friction],
            [0.0, 0.0, -1.0],
            [0.0, 0.0, 1.0],
        ]
    )
    bound = np.array([0.0, 0.0, 0.0, 0.0, -f_min, f_max])
    g = np.kron(np.eye(n_contacts), block)
    h = np.tile(bound, n_contacts)
    return g, h


class ContactForceQP:
    """Solves the floating-base contact-force QP; pyramid matrices are cached per contact count."""

    def __init__(self, friction: float, f_min: float, f_max: float, accel_weight: float, force_weight: float) -> None:
        self._friction = friction
        self._f_min = f_min
        self._f_max = f_max
        self._accel_weight = accel_weight
        self._force_weight = force_weight
        self._cache: dict[int, tuple[Array, Array, Array]] = {}

    def _matrices(self, n_contacts: int) -> tuple[Array, Array, Array]:
        if n_contacts not in self._cache:
            g_f, h = _pyramid(n_contacts, self._friction, self._f_min, self._f_max)
            n = 6 + 3 * n_contacts
            g = np.zeros((g_f.shape[0], n))
            g[:, 6:] = g_f
            weights = np.concatenate([np.full(6, self._accel_weight), np.full(3 * n_contacts, self._force_weight)])
            self._cache[n_contacts] = (np.diag(weights), g, h)
        return self._cache[n_contacts]

    def solve(
        self, mass_base: Array, bias_base: Array, contact_jacobian_base: Array, qdd_cmd: Array
    ) -> ContactSolution:
        """Solve for the base correction and the contact forces.

        ``mass_base (6, n)``: base rows of the mass matrix; ``bias_base (6,)``: base rows of ``qfrc_bias``;
        ``contact_jacobian_base (3 nc, 6)``: base columns of the stacked contact Jacobians;
        ``qdd_cmd (n,)``: the commanded generalised acceleration.
        """
        n_contacts = contact_jacobian_base.shape[0] // 3
        if n_contacts == 0:
            correction = np.asarray(np.linalg.solve(mass_base[:, :6], -(mass_base @ qdd_cmd + bias_base)), np.float64)
            return ContactSolution(correction, np.zeros((0, 3)))
        p, g, h = self._matrices(n_contacts)
        a = np.hstack([mass_base[:, :6], -contact_jacobian_base.T])
        b = -(mass_base @ qdd_cmd + bias_base)
        x = solve_qp(p, np.zeros(p.shape[0]), g, h, a, b, solver="quadprog")
        if x is None:
            raise RuntimeError("contact-force QP is infeasible")
        return ContactSolution(x[:6], x[6:].reshape(n_contacts, 3))
