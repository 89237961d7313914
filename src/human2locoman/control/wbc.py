"""The whole-body controller (adapted LocoMan controller, paper Sec. III-B).

Per control tick, from world-frame targets:

1. task-priority kinematics by null-space projection: stance feet fixed, then the torso pose, then the
   end-effector (or swing-foot) positions, then the end-effector orientations -> joint position and
   velocity commands;
2. a QP for the floating-base acceleration correction and the stance contact forces (friction pyramids);
3. feed-forward torques ``tau = M_j qdd + h_j - J_cj^T f`` (gravity, Coriolis and contact forces).

The joint PD toward the kinematic solution runs in the MuJoCo position servos at every physics step.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from human2locoman import geometry
from human2locoman.control.config import ControllerConfig
from human2locoman.control.kinematics import N_DOFS, RobotLayout, SiteJacobians, Task, prioritized_solve
from human2locoman.control.qp import ContactForceQP

Array = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


@dataclass
class WbcTargets:
    """World-frame targets of one control tick.

    ``torso_pos (3,)``, ``torso_rot (3, 3)``; ``contact_sites (k,)`` with ``contact_pos (k, 3)``: points held
    on the ground, first priority and the QP's contacts (feet; hind knees too when kneeling);
    ``point_sites (m,)`` with ``point_pos (m, 3)``: free points to place (swing feet); ``eef_pos (2, 3)``,
    ``eef_rot (2, 3, 3)`` (right, left) tracked where ``arm_active (2,)``, otherwise the manipulator holds
    ``arm_posture (2, 3)``; ``grippers (2,)``.
    """

    torso_pos: Array
    torso_rot: Array
    contact_sites: IntArray
    contact_pos: Array
    point_sites: IntArray
    point_pos: Array
    eef_pos: Array
    eef_rot: Array
    arm_active: BoolArray
    arm_posture: Array
    grippers: Array

    def copy(self) -> WbcTargets:
        return WbcTargets(**{k: np.array(v, copy=True) for k, v in vars(self).items()})


@dataclass
class JointCommand:
    """Joint ``position (18,)``, ``velocity (18,)``, feed-forward ``torque (18,)`` and ``grippers (2,)``."""

    position: Array
    velocity: Array
    torque: Array
    grippers: Array


class WholeBodyController:
    """Null-space kinematics + contact QP; reuse one instance per robot (buffers are preallocated)."""

    def __init__(self, model: mujoco.MjModel, layout: RobotLayout, config: ControllerConfig) -> None:
        self.model = model
        self.layout = layout
        self.config = config
        self._jac = SiteJacobians(model, layout)
        self._mass = np.zeros((model.nv, model.nv))
        self._qp = ContactForceQP(
            config.friction,
            config.min_normal_force,
            config.max_normal_force,
            config.base_accel_weight,
            config.force_weight,
        )
        self.contact_forces = np.zeros((0, 3))

    def _kinematic_tasks(self, data: mujoco.MjData, targets: WbcTargets, place_contacts: bool) -> list[Task]:
        """The task stack; contacts are held where they are unless ``place_contacts`` (posture solving)."""
        lay = self.layout
        columns = np.ones(N_DOFS)
        for arm in np.flatnonzero(~targets.arm_active):
            columns[6 + lay.arm_joints(arm)] = 0.0

        def points(sites: IntArray, goal: Array) -> Task:
            jacobian = np.vstack([self._jac.position(data, s) for s in sites]) * columns
            return Task(jacobian, (goal - data.site_xpos[sites]).reshape(-1), np.zeros(3 * len(sites)))

        tasks = []
        if len(targets.contact_sites):
            contacts = points(targets.contact_sites, targets.contact_pos)
            if not place_contacts:
                contacts = Task(contacts.jacobian, np.zeros_like(contacts.error), contacts.velocity)
            tasks.append(contacts)
        torso_rot = data.site_xmat[lay.trunk_site].reshape(3, 3)
        torso_err = np.concatenate(
            [
                targets.torso_pos - data.site_xpos[lay.trunk_site],
                geometry.orientation_error(targets.torso_rot, torso_rot),
            ]
        )
        tasks.append(Task(self._jac.pose(data, lay.trunk_site) * columns, torso_err, np.zeros(6)))
        pos_rows, pos_err, rot_rows, rot_err = [], [], [], []
        for arm in np.flatnonzero(targets.arm_active):
            site = lay.eef_sites[arm]
            jac = self._jac.pose(data, site) * columns
            pos_rows.append(jac[:3])
            pos_err.append(targets.eef_pos[arm] - data.site_xpos[site])
            rot_rows.append(jac[3:])
            rot_err.append(geometry.orientation_error(targets.eef_rot[arm], data.site_xmat[site].reshape(3, 3)))
        for site, goal in zip(targets.point_sites, targets.point_pos, strict=True):
            pos_rows.append(self._jac.position(data, site) * columns)
            pos_err.append(goal - data.site_xpos[site])
        if pos_rows:
            tasks.append(Task(np.vstack(pos_rows), np.concatenate(pos_err), np.zeros(3 * len(pos_rows))))
        if rot_rows:
            tasks.append(Task(np.vstack(rot_rows), np.concatenate(rot_err), np.zeros(3 * len(rot_rows))))
        return tasks

    def _base_acceleration(self, data: mujoco.MjData, targets: WbcTargets) -> Array:
        """Desired base acceleration in free-joint coordinates (world linear, local angular), ``(6,)``."""
        cfg, lay = self.config, self.layout
        rot = data.site_xmat[lay.trunk_site].reshape(3, 3)
        vel = data.qvel[lay.base_dof : lay.base_dof + 6]
        omega_world = rot @ vel[3:]
        linear = (
            cfg.base_kp_linear * (targets.torso_pos - data.site_xpos[lay.trunk_site]) - cfg.base_kd_linear * vel[:3]
        )
        angular = (
            cfg.base_kp_angular * geometry.orientation_error(targets.torso_rot, rot) - cfg.base_kd_angular * omega_world
        )
        return np.concatenate([linear, rot.T @ angular])

    def compute(self, data: mujoco.MjData, targets: WbcTargets) -> JointCommand:
        """One control tick on ``data`` (kinematics and ``qM``/``qfrc_bias`` must be current)."""
        lay, cfg = self.layout, self.config
        q = data.qpos[lay.joint_qpos]
        delta, qdot = prioritized_solve(self._kinematic_tasks(data, targets, False), N_DOFS, cfg.ik_damping)
        position = q + np.clip(delta[6:], -cfg.max_joint_step, cfg.max_joint_step)
        velocity = qdot[6:].copy()
        for arm in np.flatnonzero(~targets.arm_active):
            joints = lay.arm_joints(arm)
            position[joints] = targets.arm_posture[arm]
            velocity[joints] = 0.0
        position = np.clip(position, lay.joint_range[:, 0], lay.joint_range[:, 1])

        mujoco.mj_fullM(self.model, data, self._mass)
        mass = self._mass[np.ix_(lay.dofs, lay.dofs)]
        bias = data.qfrc_bias[lay.dofs]
        qdd = np.zeros(N_DOFS)
        qdd[:6] = self._base_acceleration(data, targets)
        sites = targets.contact_sites
        jc = np.vstack([self._jac.position(data, s) for s in sites]) if len(sites) else np.zeros((0, N_DOFS))
        solution = self._qp.solve(mass[:6], bias[:6], jc[:, :6], qdd)
        qdd[:6] += solution.base_correction
        self.contact_forces = solution.forces
        torque = mass[6:] @ qdd + bias[6:] - jc[:, 6:].T @ solution.forces.reshape(-1)
        return JointCommand(position, velocity, torque, targets.grippers.copy())

    def apply(self, data: mujoco.MjData, command: JointCommand) -> None:
        """Write ``command`` to the servos: ``ctrl = q_des + (tau_ff + kv dq_des) / kp``."""
        lay = self.layout
        data.ctrl[lay.actuators] = command.position + (command.torque + lay.kv * command.velocity) / lay.kp
        data.ctrl[lay.gripper_actuators] = np.clip(command.grippers, lay.gripper_range[:, 0], lay.gripper_range[:, 1])

    def kinematic_step(self, data: mujoco.MjData, targets: WbcTargets) -> Array:
        """One prioritized configuration step ``(24,)`` toward ``targets`` (kinematics of ``data`` current)."""
        delta, _ = prioritized_solve(self._kinematic_tasks(data, targets, True), N_DOFS, self.config.ik_damping)
        for arm in np.flatnonzero(~targets.arm_active):
            joints = 6 + self.layout.arm_joints(arm)
            delta[joints] = targets.arm_posture[arm] - data.qpos[self.layout.joint_qpos[joints - 6]]
        return delta

    def solve_configuration(self, data: mujoco.MjData, targets: WbcTargets, iterations: int, tolerance: float) -> float:
        """Iterate ``kinematic_step`` on a scratch ``data`` (its qpos is overwritten); returns the last step norm.

        Joints are not clamped to their limits, so the caller can check the solution against them.
        """
        step = np.zeros(self.model.nv)
        norm = np.inf
        for _ in range(iterations):
            mujoco.mj_kinematics(self.model, data)
            mujoco.mj_comPos(self.model, data)
            delta = np.clip(self.kinematic_step(data, targets), -self.config.max_joint_step, self.config.max_joint_step)
            norm = float(np.linalg.norm(delta))
            if norm < tolerance:
                break
            step[:] = 0.0
            step[self.layout.dofs] = delta
            mujoco.mj_integratePos(self.model, data.qpos, step, 1.0)
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_comPos(self.model, data)
        return norm
