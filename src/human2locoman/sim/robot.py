"""The LocoMan robot in MuJoCo: names, constants, and ``LocoManRobot``, the controller-driven wrapper."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from human2locoman import geometry
from human2locoman.contract import (
    BODY,
    COMMAND_DIM,
    EEF,
    GRIPPER_CLOSED,
    GRIPPERS,
    HANDS,
    JOINT_NAMES,
    LEGS,
)
from human2locoman.control.config import ControllerConfig, RobotConfig
from human2locoman.control.kinematics import RobotLayout, robot_com
from human2locoman.control.modes import Keyframe, ModeSpec, Stage, mode_spec, transition_keyframes
from human2locoman.control.safety import SafetyFilter, SafetyReport, clip_command
from human2locoman.control.smoothing import step_command
from human2locoman.control.wbc import WbcTargets, WholeBodyController
from human2locoman.errors import UserError

ASSETS = Path(str(resources.files("human2locoman.sim") / "assets"))
LOCOMAN_XML = ASSETS / "locoman.xml"
SCENE_XML = ASSETS / "locoman_scene.xml"

GRIPPER_JOINTS = ("right_gripper_joint", "left_gripper_joint")
ACTUATOR_NAMES = tuple(f"{leg}_{part}" for leg in LEGS for part in ("hip", "thigh", "calf")) + tuple(
    f"{arm}_manipulator{i}" for arm in HANDS for i in (1, 2, 3)
)
GRIPPER_ACTUATORS = ("right_gripper", "left_gripper")
TRUNK_SITE = "trunk"
FOOT_SITES = tuple(f"{leg}_foot" for leg in LEGS)
KNEE_SITES = tuple(f"{leg}_knee" for leg in LEGS)
EEF_SITES = ("right_eef", "left_eef")

TOTAL_MASS = 13.28


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    index = mujoco.mj_name2id(model, kind, name)
    if index < 0:
        raise KeyError(f"model has no {kind.name.lower().removeprefix('mjobj_')} named {name!r}")
    return int(index)


def robot_layout(model: mujoco.MjModel, prefix: str = "") -> RobotLayout:
    """Resolve the robot's ids in ``model`` (names optionally prefixed, e.g. by ``MjSpec.attach``)."""

    def ids(kind: mujoco.mjtObj, names: tuple[str, ...]) -> np.ndarray:
        return np.array([_id(model, kind, prefix + n) for n in names], dtype=np.int64)

    joints = ids(mujoco.mjtObj.mjOBJ_JOINT, JOINT_NAMES)
    grippers = ids(mujoco.mjtObj.mjOBJ_JOINT, GRIPPER_JOINTS)
    actuators = ids(mujoco.mjtObj.mjOBJ_ACTUATOR, ACTUATOR_NAMES)
    trunk = _id(model, mujoco.mjtObj.mjOBJ_BODY, prefix + "trunk")
    root = int(model.body_jntadr[trunk])
    if root < 0 or model.jnt_type[root] != mujoco.mjtJoint.mjJNT_FREE:
        raise KeyError("the robot's trunk has no free joint")
    base_dof = int(model.jnt_dofadr[root])
    joint_dof = model.jnt_dofadr[joints].astype(np.int64)
    bodies = np.array([b for b in range(model.nbody) if _descends(model, b, trunk)], dtype=np.int64)
    return RobotLayout(
        trunk_body=trunk,
        base_qpos=int(model.jnt_qposadr[root]),
        base_dof=base_dof,
        joint_qpos=model.jnt_qposadr[joints].astype(np.int64),
        joint_dof=joint_dof,
        joint_range=model.jnt_range[joints].copy(),
        dofs=np.concatenate([np.arange(base_dof, base_dof + 6), joint_dof]),
        actuators=actuators,
        kp=model.actuator_gainprm[actuators, 0].copy(),
        kv=-model.actuator_biasprm[actuators, 2].copy(),
        effort=model.actuator_forcerange[actuators, 1].copy(),
        gripper_actuators=ids(mujoco.mjtObj.mjOBJ_ACTUATOR, GRIPPER_ACTUATORS),
        gripper_qpos=model.jnt_qposadr[grippers].astype(np.int64),
        gripper_dof=model.jnt_dofadr[grippers].astype(np.int64),
        gripper_range=model.jnt_range[grippers].copy(),
        trunk_site=_id(model, mujoco.mjtObj.mjOBJ_SITE, prefix + TRUNK_SITE),
        foot_sites=ids(mujoco.mjtObj.mjOBJ_SITE, FOOT_SITES),
        knee_sites=ids(mujoco.mjtObj.mjOBJ_SITE, KNEE_SITES),
        eef_sites=ids(mujoco.mjtObj.mjOBJ_SITE, EEF_SITES),
        robot_bodies=bodies,
    )


def _descends(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body > 0:
        if body == ancestor:
            return True
        body = int(model.body_parentid[body])
    return False


class CommandError(UserError):
    """A robot command of the wrong shape or with non-finite values."""


@dataclass
class RobotState:
    """Robot observation in the unified frame (xyz + rpy poses) and tracking errors against its target.

    ``body (6,)``, ``eef (12,)`` right then left, ``eef_to_body (12,)`` (schema definition), ``gripper (2,)``,
    ``joint_pos``, ``joint_vel (18,)``; errors: ``body_error (2,)`` (metres, radians), ``eef_error (2, 2)``
    (per arm: metres, radians; zero for folded arms), ``gripper_error (2,)`` radians.
    """

    mode: str
    body: np.ndarray
    eef: np.ndarray
    eef_to_body: np.ndarray
    gripper: np.ndarray
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    body_error: np.ndarray
    eef_error: np.ndarray
    gripper_error: np.ndarray


@dataclass(frozen=True)
class _Posture:
    """A settled configuration: robot ``qpos`` block values, world frame (trunk over the origin)."""

    base: np.ndarray
    joints: np.ndarray
    grippers: np.ndarray


_POSTURES: dict[tuple[str, ControllerConfig], _Posture] = {}


@dataclass
class _Segment:
    """One running keyframe (or stage) of a transition: interpolation ``start`` -> ``goal`` targets over
    ``duration`` seconds."""

    keyframe: Keyframe | Stage
    mode: str
    start: WbcTargets
    goal: WbcTargets
    duration: float
    elapsed: float = 0.0


def _after_reset(targets: WbcTargets | None) -> WbcTargets:
    """``targets``, which ``LocoManRobot.reset`` sets; a RuntimeError on a robot never reset."""
    if targets is None:
        raise RuntimeError("LocoManRobot: call reset() first")
    return targets


def _site_targets(model: mujoco.MjModel, prefix: str, names: tuple[str, ...]) -> np.ndarray:
    return np.array([_id(model, mujoco.mjtObj.mjOBJ_SITE, prefix + n) for n in names], dtype=np.int64)


class LocoManRobot:
    """The simulated LocoMan driven by the whole-body controller.

    Works on any ``model``/``data`` that contain the robot (names may carry ``config.prefix``); the caller
    owns them and steps physics only through ``step()``. Commands are 20-value unified-frame vectors
    ``[body xyz rpy | right eef xyz rpy | left eef xyz rpy | grippers]``; the unified frame is the trunk's
    nominal pose at ``reset``, gravity aligned (x forward, y left, z up). Each command goes through the
    safety filter (rejected -> the previous command is kept) and is approached at bounded speed.

    Modes: ``stance`` (four feet), ``unimanual-right``/``-left`` (three feet, torso moves in 6D, one gripper),
    ``bimanual`` (reared up, kneeling on the hind shins with the trunk pitched up by 0.7 rad, both grippers;
    the body command is ignored). Parts of the command a mode does not use are ignored. ``transition(mode)``
    runs a scripted, physically simulated transition in the next ``step()``s (between any two modes; to and
    from bimanual through statically stable stages on the hind feet and knees).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, config: RobotConfig | None = None) -> None:
        self.model = model
        self.data = data
        self.config = config or RobotConfig()
        self.layout = robot_layout(model, self.config.prefix)
        self.controller = WholeBodyController(model, self.layout, self.config.controller)
        self.safety = SafetyFilter(self.controller, self.config.safety)
        self.last_report = SafetyReport()
        self.mode = "stance"
        self.unified_frame = np.eye(4)
        self._scratch = mujoco.MjData(model)
        self._tick = 0
        self._control_dt = model.opt.timestep * self.config.controller.decimation
        self._goal = np.zeros(COMMAND_DIM)
        self._command = np.zeros(COMMAND_DIM)
        self._targets: WbcTargets | None = None
        self._keyframes: list[tuple[Keyframe | Stage, str]] = []
        self._segment: _Segment | None = None
        self._start_frame = np.eye(4)
        self._home: WbcTargets | None = None

    # ----------------------------------------------------------------------------------------- reset
    def reset(self, mode: str = "stance", rng: np.random.Generator | None = None) -> None:
        """Jump to ``mode``'s settled posture (randomised by ``rng`` within the reference ranges) and settle."""
        mode_spec(mode)
        lay, data = self.layout, self.data
        posture = self._posture(mode)
        data.qpos[lay.base_qpos : lay.base_qpos + 7] = posture.base
        data.qpos[lay.joint_qpos] = posture.joints
        data.qpos[lay.gripper_qpos] = posture.grippers
        data.qvel[lay.dofs] = 0.0
        data.qvel[lay.gripper_dof] = 0.0
        mujoco.mj_forward(self.model, data)
        self.mode = mode
        self._tick = 0
        self._keyframes, self._segment = [], None
        nominal = self._nominal_targets(mode)
        torso_yaw = geometry.matrix_to_rpy(nominal.torso_rot)[2]
        self.unified_frame = geometry.make_pose(geometry.rot_z(torso_yaw), nominal.torso_pos)
        targets = nominal.copy()
        if rng is not None:
            targets = self._randomised(mode, targets, rng)
        self._targets = targets
        self._home = nominal
        self._command = self._targets_to_command(targets)
        self._goal = self._command.copy()
        self.last_report = SafetyReport()
        for _ in range(round(self.config.settle_seconds / self.model.opt.timestep)):
            self.step()

    def _randomised(self, mode: str, targets: WbcTargets, rng: np.random.Generator) -> WbcTargets:
        """Reference reset ranges: body pitch 0..0.05, yaw +-0.03 (unimanual); manipulator angles +-0.02."""
        spec = mode_spec(mode)
        if mode.startswith("unimanual"):
            offset = geometry.rpy_to_matrix([0.0, rng.uniform(0.0, 0.05), rng.uniform(-0.03, 0.03)])
            targets.torso_rot = targets.torso_rot @ offset
        joints = np.array(spec.joints)
        scratch = self._scratch
        scratch.qpos[:] = self.data.qpos
        for arm in np.flatnonzero(spec.arms):
            ids = self.layout.arm_joints(arm)
            scratch.qpos[self.layout.joint_qpos[ids]] = joints[ids] + rng.uniform(-0.02, 0.02, 3)
        mujoco.mj_kinematics(self.model, scratch)
        for arm in np.flatnonzero(spec.arms):
            site = self.layout.eef_sites[arm]
            rotation = targets.torso_rot @ self.data.site_xmat[self.layout.trunk_site].reshape(3, 3).T
            anchor = self.data.site_xpos[self.layout.trunk_site]
            targets.eef_pos[arm] = anchor + rotation @ (scratch.site_xpos[site] - anchor)
            targets.eef_rot[arm] = rotation @ scratch.site_xmat[site].reshape(3, 3)
        return targets

    # ------------------------------------------------------------------------------------- postures
    def _posture(self, mode: str) -> _Posture:
        key = (mode, self.config.controller)
        if key not in _POSTURES:
            _POSTURES[key] = _settle_posture(mode, self.config.controller)
        return _POSTURES[key]

    def _posture_kinematics(self, mode: str) -> mujoco.MjData:
        """The scratch data placed at ``mode``'s settled posture, kinematics computed."""
        lay, scratch, posture = self.layout, self._scratch, self._posture(mode)
        scratch.qpos[:] = self.data.qpos
        scratch.qpos[lay.base_qpos : lay.base_qpos + 7] = posture.base
        scratch.qpos[lay.joint_qpos] = posture.joints
        mujoco.mj_kinematics(self.model, scratch)
        return scratch

    def _nominal_targets(self, mode: str) -> WbcTargets:
        """World targets of ``mode``'s settled posture, by forward kinematics in this model."""
        scratch = self._posture_kinematics(mode)
        grippers = self._posture(mode).grippers
        return _fk_targets(self.model, scratch, self.layout, mode_spec(mode), self.config.prefix, grippers)

    # ------------------------------------------------------------------------------------- commands
    def default_command(self) -> np.ndarray:
        """The current mode's nominal command ``(20,)`` in the unified frame (where the mode was entered)."""
        return self._targets_to_command(_after_reset(self._home))

    def accepted_command(self) -> np.ndarray:
        """``(20,)`` the goal command tracked now: the last one the safety filter accepted (as clipped by
        ``set_target``), or the mode's nominal command after ``reset`` or a finished transition. While a
        transition runs, commands are ignored and this stays the goal held when it started."""
        return self._goal.copy()

    def set_target(self, command: np.ndarray) -> SafetyReport:
        """Set the goal command ``(20,)``; when unsafe the previous goal is kept. Returns ``last_report``.

        Body roll/pitch/yaw are clipped to the command ranges (+-0.40, +-0.25, +-0.40 rad), grippers to
        their range; ignored while a transition runs.
        """
        goal = np.asarray(command, dtype=np.float64)
        if goal.shape != (COMMAND_DIM,):
            raise CommandError(f"robot command must have shape ({COMMAND_DIM},), got {goal.shape}")
        if not np.all(np.isfinite(goal)):
            raise CommandError("robot command contains NaN or infinite values")
        goal = clip_command(goal, self.mode)
        if self.in_transition or np.array_equal(goal, self._goal):
            return self.last_report
        self.last_report = self.safety.check(self._command_to_targets(goal), self.data.qpos)
        if self.last_report.ok:
            self._goal = goal
        return self.last_report

    def _command_to_targets(self, command: np.ndarray) -> WbcTargets:
        """World targets of a unified-frame command in the current mode (unused parts from nominal)."""
        spec = mode_spec(self.mode)
        targets = _after_reset(self._targets).copy()
        frame = self.unified_frame
        if self.mode != "bimanual":
            body = geometry.pose_compose(frame, geometry.xyzrpy_to_pose(command[BODY]))
            targets.torso_pos, targets.torso_rot = body[:3, 3], body[:3, :3]
        for arm in np.flatnonzero(spec.arms):
            eef = geometry.pose_compose(frame, geometry.xyzrpy_to_pose(command[EEF[HANDS[arm]]]))
            targets.eef_pos[arm], targets.eef_rot[arm] = eef[:3, 3], eef[:3, :3]
        targets.grippers = command[GRIPPERS].copy()
        return targets

    def _targets_to_command(self, targets: WbcTargets) -> np.ndarray:
        inverse = geometry.pose_inverse(self.unified_frame)
        command = np.empty(COMMAND_DIM)
        command[BODY] = geometry.pose_to_xyzrpy(inverse @ geometry.make_pose(targets.torso_rot, targets.torso_pos))
        for arm in range(2):
            eef = inverse @ geometry.make_pose(targets.eef_rot[arm], targets.eef_pos[arm])
            command[EEF[HANDS[arm]]] = geometry.pose_to_xyzrpy(eef)
        command[GRIPPERS] = targets.grippers
        return command

    # ------------------------------------------------------------------------------------ transitions
    @property
    def in_transition(self) -> bool:
        return bool(self._keyframes) or self._segment is not None

    def transition(self, mode: str) -> None:
        """Start the scripted transition from the current mode to ``mode`` (runs inside ``step()``)."""
        self._keyframes = [(k, mode) for k in transition_keyframes(self.mode, mode, self.config.transition_seconds)]
        self._start_frame = self._anchor(self.mode)

    def _stage_targets(self, stage: Stage) -> WbcTargets:
        """World targets of a transition ``stage``: its start-posture targets moved to where the transition began."""
        lay, data, frame, prefix = self.layout, self.data, self._start_frame, self.config.prefix
        current = _after_reset(self._targets)
        contact_sites = _site_targets(self.model, prefix, stage.contacts)
        point_sites = _site_targets(self.model, prefix, tuple(name for name, _ in stage.points))
        torso_pos, torso_rot = current.torso_pos.copy(), current.torso_rot.copy()
        if stage.torso is not None:
            x, y, height, pitch = stage.torso
            torso_pos = geometry.transform_points(frame, np.array([[x, y, height]]))[0]
            torso_rot = frame[:3, :3] @ geometry.rpy_to_matrix([0.0, -pitch, 0.0])
        folded = self._posture("stance").joints
        return WbcTargets(
            torso_pos=torso_pos,
            torso_rot=torso_rot,
            contact_sites=contact_sites,
            contact_pos=data.site_xpos[contact_sites].copy().reshape(-1, 3),
            point_sites=point_sites,
            point_pos=geometry.transform_points(frame, np.array([p for _, p in stage.points]).reshape(-1, 3)),
            eef_pos=data.site_xpos[lay.eef_sites].copy(),
            eef_rot=data.site_xmat[lay.eef_sites].reshape(2, 3, 3).copy(),
            arm_active=np.zeros(2, dtype=bool),
            arm_posture=np.stack([folded[lay.arm_joints(0)], folded[lay.arm_joints(1)]]),
            grippers=current.grippers.copy(),
        )

    def _keyframe_targets(self, keyframe: Keyframe) -> WbcTargets:
        """World targets of ``keyframe``, re-anchored to where the robot's ground contacts really are."""
        lay, data, current = self.layout, self.data, _after_reset(self._targets)
        torso = self._nominal_targets(keyframe.torso)
        contact_spec = mode_spec(keyframe.contacts)
        contact_sites = _site_targets(self.model, self.config.prefix, contact_spec.contacts)
        contact_pos = data.site_xpos[contact_sites].copy().reshape(-1, 3)
        points_at = self._nominal_targets(keyframe.points_at)
        point_sites = _site_targets(self.model, self.config.prefix, keyframe.points)
        point_pos = self._posture_kinematics(keyframe.points_at).site_xpos[point_sites].copy().reshape(-1, 3)
        posture = self._posture(keyframe.arm_posture).joints
        targets = WbcTargets(
            torso_pos=torso.torso_pos,
            torso_rot=torso.torso_rot,
            contact_sites=contact_sites,
            contact_pos=contact_pos,
            point_sites=point_sites,
            point_pos=point_pos,
            eef_pos=points_at.eef_pos,
            eef_rot=points_at.eef_rot,
            arm_active=np.array(keyframe.arms),
            arm_posture=np.stack([posture[lay.arm_joints(0)], posture[lay.arm_joints(1)]]),
            grippers=current.grippers.copy(),
        )
        return _moved(targets, self._anchor(keyframe.contacts))

    def _anchor(self, mode: str) -> np.ndarray:
        """Planar move ``(4, 4)`` taking ``mode``'s nominal ground support onto the measured one."""
        nominal = self._nominal_targets(mode)
        sites = nominal.contact_sites
        nominal_centre = self._posture_kinematics(mode).site_xpos[sites].mean(axis=0)
        measured_centre = self.data.site_xpos[sites].mean(axis=0)
        trunk = self.layout.trunk_site
        yaw = geometry.matrix_to_rpy(self.data.site_xmat[trunk].reshape(3, 3))[2]
        nominal_yaw = geometry.matrix_to_rpy(nominal.torso_rot)[2]
        rotation = geometry.rot_z(yaw - nominal_yaw)
        move = geometry.make_pose(rotation, measured_centre - rotation @ nominal_centre)
        move[2, 3] = 0.0
        return move

    def _start_targets(self, goal: WbcTargets) -> WbcTargets:
        """The current state in ``goal``'s structure: where an interpolated segment starts."""
        lay, data, current = self.layout, self.data, _after_reset(self._targets)
        start = goal.copy()
        start.torso_pos = current.torso_pos.copy()
        start.torso_rot = current.torso_rot.copy()
        start.point_pos = data.site_xpos[goal.point_sites].copy().reshape(-1, 3)
        start.eef_pos = data.site_xpos[lay.eef_sites].copy()
        start.eef_rot = data.site_xmat[lay.eef_sites].reshape(2, 3, 3).copy()
        joints = data.qpos[lay.joint_qpos]
        start.arm_posture = np.stack([joints[lay.arm_joints(0)], joints[lay.arm_joints(1)]])
        return start

    def _advance_transition(self) -> None:
        if self._segment is None:
            keyframe, mode = self._keyframes.pop(0)
            goal = self._stage_targets(keyframe) if isinstance(keyframe, Stage) else self._keyframe_targets(keyframe)
            self._segment = _Segment(keyframe, mode, self._start_targets(goal), goal, keyframe.duration)
        segment = self._segment
        segment.elapsed += self._control_dt
        s = 1.0 if segment.duration <= 0.0 else min(1.0, segment.elapsed / segment.duration)
        s = s * s * (3.0 - 2.0 * s)
        self._targets = _interpolate(segment.start, segment.goal, s)
        self.controller.apply(self.data, self.controller.compute(self.data, self._targets))
        if segment.elapsed >= segment.duration:
            self._segment = None
            if not self._keyframes:
                self.mode = segment.mode
                self._home = self._targets.copy()
                self._command = self._targets_to_command(self._targets)
                self._goal = self._command.copy()

    # ------------------------------------------------------------------------------------------ step
    def step(self) -> None:
        """One 400 Hz physics step; every ``decimation`` steps the controller recomputes its command."""
        _after_reset(self._targets)
        mujoco.mj_step1(self.model, self.data)
        if self._tick % self.config.controller.decimation == 0:
            if self.in_transition:
                self._advance_transition()
            else:
                self._track_command()
        mujoco.mj_step2(self.model, self.data)
        self._tick += 1

    def _track_command(self) -> None:
        command = step_command(self._command, self._goal, self._control_dt, self.config.smoothing)
        if not np.array_equal(command, self._command):
            self._command = command
            self._targets = self._command_to_targets(command)
        self.controller.apply(self.data, self.controller.compute(self.data, _after_reset(self._targets)))

    # ----------------------------------------------------------------------------------------- state
    def state(self) -> RobotState:
        """Observation of the robot in the unified frame with tracking errors against the current target."""
        lay, data, targets = self.layout, self.data, _after_reset(self._targets)
        inverse = geometry.pose_inverse(self.unified_frame)
        torso_rot = data.xmat[lay.trunk_body].reshape(3, 3)
        torso_pos = data.xpos[lay.trunk_body]
        body = geometry.pose_to_xyzrpy(inverse @ geometry.make_pose(torso_rot, torso_pos))
        eef = np.empty(12)
        eef_to_body = np.empty(12)
        eef_error = np.zeros((2, 2))
        unified_torso = inverse[:3, :3] @ torso_rot
        for arm in range(2):
            site = lay.eef_sites[arm]
            rot = data.site_xmat[site].reshape(3, 3)
            pose = inverse @ geometry.make_pose(rot, data.site_xpos[site])
            eef[6 * arm : 6 * arm + 6] = geometry.pose_to_xyzrpy(pose)
            eef_to_body[6 * arm : 6 * arm + 3] = pose[:3, 3] - body[:3]
            eef_to_body[6 * arm + 3 : 6 * arm + 6] = geometry.matrix_to_rpy(unified_torso.T @ pose[:3, :3])
            if targets.arm_active[arm]:
                eef_error[arm] = (
                    np.linalg.norm(targets.eef_pos[arm] - data.site_xpos[site]),
                    geometry.rotation_angle(targets.eef_rot[arm], rot),
                )
        gripper = data.qpos[lay.gripper_qpos].copy()
        return RobotState(
            mode=self.mode,
            body=body,
            eef=eef,
            eef_to_body=eef_to_body,
            gripper=gripper,
            joint_pos=data.qpos[lay.joint_qpos].copy(),
            joint_vel=data.qvel[lay.joint_dof].copy(),
            body_error=np.array(
                [
                    np.linalg.norm(targets.torso_pos - torso_pos),
                    geometry.rotation_angle(targets.torso_rot, torso_rot),
                ]
            ),
            eef_error=eef_error,
            gripper_error=np.abs(targets.grippers - gripper),
        )


def _moved(targets: WbcTargets, move: np.ndarray) -> WbcTargets:
    """``targets`` with torso, placed points and end effectors moved rigidly by ``move (4, 4)``."""
    out = targets.copy()
    rotation, shift = move[:3, :3], move[:3, 3]
    out.torso_pos = rotation @ targets.torso_pos + shift
    out.torso_rot = rotation @ targets.torso_rot
    out.point_pos = targets.point_pos @ rotation.T + shift
    out.eef_pos = targets.eef_pos @ rotation.T + shift
    out.eef_rot = rotation @ targets.eef_rot
    return out


def _interpolate(start: WbcTargets, goal: WbcTargets, s: float) -> WbcTargets:
    """Positions linearly, rotations by slerp, ``s`` in [0, 1]; structure and contacts from ``goal``."""
    out = goal.copy()

    def rot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return geometry.quat_to_matrix(geometry.slerp(geometry.matrix_to_quat(a), geometry.matrix_to_quat(b), s))

    out.torso_pos = (1 - s) * start.torso_pos + s * goal.torso_pos
    out.torso_rot = rot(start.torso_rot, goal.torso_rot)
    out.point_pos = (1 - s) * start.point_pos + s * goal.point_pos
    out.eef_pos = (1 - s) * start.eef_pos + s * goal.eef_pos
    out.eef_rot = rot(start.eef_rot, goal.eef_rot)
    out.arm_posture = (1 - s) * start.arm_posture + s * goal.arm_posture
    return out


def _fk_targets(
    model: mujoco.MjModel, data: mujoco.MjData, layout: RobotLayout, spec: ModeSpec, prefix: str, grippers: np.ndarray
) -> WbcTargets:
    """Targets equal to the current kinematics of ``data`` with ``spec``'s structure."""
    contact_sites = _site_targets(model, prefix, spec.contacts)
    point_sites = _site_targets(model, prefix, spec.points)
    joints = data.qpos[layout.joint_qpos]
    return WbcTargets(
        torso_pos=data.site_xpos[layout.trunk_site].copy(),
        torso_rot=data.site_xmat[layout.trunk_site].reshape(3, 3).copy(),
        contact_sites=contact_sites,
        contact_pos=data.site_xpos[contact_sites].copy().reshape(-1, 3),
        point_sites=point_sites,
        point_pos=data.site_xpos[point_sites].copy().reshape(-1, 3),
        eef_pos=data.site_xpos[layout.eef_sites].copy(),
        eef_rot=data.site_xmat[layout.eef_sites].reshape(2, 3, 3).copy(),
        arm_active=np.array(spec.arms),
        arm_posture=np.stack([joints[layout.arm_joints(0)], joints[layout.arm_joints(1)]]),
        grippers=np.array(grippers, dtype=np.float64),
    )


def _settle_posture(mode: str, controller: ControllerConfig, settle_seconds: float = 1.5) -> _Posture:
    """Solve ``mode``'s posture kinematically on the robot-only scene, then settle it physically.

    The contacts of the initial guess are put on the ground where they are; for balanced modes the trunk
    shifts until the centre of mass is over the contacts' centroid. Runs once per mode and controller.
    """
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    layout = robot_layout(model)
    wbc = WholeBodyController(model, layout, controller)
    spec = mode_spec(mode)
    grippers = np.full(2, GRIPPER_CLOSED)
    rpy = np.array(spec.torso_rpy)
    data.qpos[layout.base_qpos : layout.base_qpos + 3] = (0.0, 0.0, spec.torso_height)
    data.qpos[layout.base_qpos + 3 : layout.base_qpos + 7] = geometry.rpy_to_quat(rpy)
    data.qpos[layout.joint_qpos] = spec.joints
    data.qpos[layout.gripper_qpos] = grippers
    mujoco.mj_kinematics(model, data)
    contact_sites = _site_targets(model, "", spec.contacts)
    ground = np.array([_ground_height(model, s) for s in contact_sites])
    targets = _fk_targets(model, data, layout, spec, "", grippers)
    targets.contact_pos[:, 2] = ground
    targets.arm_active = np.zeros(2, dtype=bool)
    for _ in range(8 if spec.balance else 1):
        wbc.solve_configuration(data, targets, 40, 1e-9)
        if spec.balance:
            com = robot_com(model, data, layout)
            targets.torso_pos[:2] += targets.contact_pos[:, :2].mean(axis=0) - com[:2]
    final = _fk_targets(model, data, layout, spec, "", grippers)
    final.contact_pos = targets.contact_pos
    mujoco.mj_forward(model, data)
    for i in range(round(settle_seconds / model.opt.timestep)):
        mujoco.mj_step1(model, data)
        if i % controller.decimation == 0:
            wbc.apply(data, wbc.compute(data, final))
        mujoco.mj_step2(model, data)
    return _Posture(
        base=data.qpos[layout.base_qpos : layout.base_qpos + 7].copy(),
        joints=data.qpos[layout.joint_qpos].copy(),
        grippers=data.qpos[layout.gripper_qpos].copy(),
    )


def _ground_height(model: mujoco.MjModel, site: int) -> float:
    """Height of a contact site's centre when touching flat ground at z = 0 (foot radius, knee capsule)."""
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, site) or ""
    if name.endswith("_foot"):
        return 0.02
    if name.endswith("_knee"):
        return 0.012
    return 0.0
