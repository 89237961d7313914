"""Operation modes: their nominal postures, contact sets and the scripted transitions between them.

Postures are defined for the robot alone, trunk above the world origin facing +x, and solved kinematically
(the WBC's own prioritized IK) so that the centre of mass lies over the support polygon (unimanual: the
centroid of the three stance feet), then settled physically. Bimanual mode is a supported sitting posture
(no dynamic two-foot balance): the trunk pitched up by 0.9 rad, its rear corners and the hind thighs lying
forward on the ground carry the load (centre of mass between them), both front legs manipulate.

It sits rather than rears up on the hind feet because the tasks' bimanual scenes fix its workspace
(``BIMANUAL_WORKSPACE``): head eyes within 5 cm / 5 deg of this posture's keep the trunk pitched up by
0.9 +- 0.09 rad with the hind hips 3-9 cm above the ground, and from there no hind-leg configuration puts a
foot on the ground nearer than 13 cm behind the centre of mass (the legs' 0.213 m links, the thigh's 4.501 rad
limit; ``test_rearing_on_the_hind_feet_cannot_keep_the_workspace``). Standing up from sitting is a sequence of
statically stable stages (``_stand_up_stages``).

Joint tuples are (hip, thigh, calf) per leg and (joint 1, 2, 3) per manipulator, right side; left-side
values are mirrored (hip and manipulator joints 2, 3 change sign).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from human2locoman.errors import ConfigError

MODES = ("stance", "unimanual-right", "unimanual-left", "bimanual")
FOLDED_ARM = (-3.1, 0.0, 0.0)
MANIPULATION_ARM = (-np.pi / 8, 0.0, 1.57)
STANCE_LEG = (0.0, 0.9, -1.8)
LIFTED_FRONT_LEG = (0.0, -0.1, -1.4)
STANCE_HEIGHT = 0.2848
BIMANUAL_PITCH = -0.9
SITTING_HIND_LEG = (0.0, -0.58, -2.7)
SITTING_FRONT_LEG = (0.0, 0.2, -1.0)
TORSO_RPY_RANGE = (0.40, 0.25, 0.40)


@dataclass(frozen=True)
class WorkspaceFrame:
    """One frame the tasks' bimanual scenes are built around: a site (``kind`` "site") or camera ("camera")
    ``name``, its world ``position (3,)`` and ``rpy (3,)`` after ``reset("bimanual")`` (robot alone, trunk
    over the origin facing +x), and how far a bimanual posture may move it (metres, radians)."""

    kind: str
    name: str
    position: tuple[float, float, float]
    rpy: tuple[float, float, float]
    position_tolerance: float
    angle_tolerance: float


_GRIPPER_TOLERANCE = (0.02, float(np.radians(5.0)))
_CAMERA_TOLERANCE = (0.05, float(np.radians(5.0)))
BIMANUAL_WORKSPACE = (
    WorkspaceFrame("site", "right_eef", (0.5971, -0.1728, 0.3014), (-2.0919, -0.0007, 1.5712), *_GRIPPER_TOLERANCE),
    WorkspaceFrame("site", "left_eef", (0.5971, 0.1728, 0.3014), (2.0919, -0.0007, -1.5712), *_GRIPPER_TOLERANCE),
    WorkspaceFrame("camera", "main_left", (0.1106, 0.03, 0.3694), (1.7706, 0.0, -1.5708), *_CAMERA_TOLERANCE),
    WorkspaceFrame("camera", "main_right", (0.1106, -0.03, 0.3694), (1.7706, 0.0, -1.5708), *_CAMERA_TOLERANCE),
)
"""The bimanual workspace that the toy-collection, shoe-rack and pouring robot operators and scenes assume:
the grippers' rest poses (2 cm, 5 deg) and the head eyes (5 cm, 5 deg: both grippers and the table in view).
Any bimanual posture must keep it (``tests/control/test_bimanual_workspace.py``)."""
UNIMANUAL_RIGHT_TORSO_ENVELOPE = ((-0.40, 0.40), (-0.25, 0.196), (-0.350, 0.40))
"""Torso (roll, pitch, yaw) commands (rad, one axis at a time, unified frame) that the safety filter accepts in
unimanual-right with the gripper held at its nominal pose: roll and nose-up pitch reach the reference ranges;
nose-down pitch stops at 0.196 rad, where the lifted leg's gripper reaches the height of the hip's roll axis
(manipulability of the leg's 3x3 Jacobian falls to the 0.0026 threshold: ``singular_right``); yaw toward the
lifted side stops at 0.350 rad, where the lifted leg's hip reaches its 0.863 rad limit (``joint_limit``).
Unimanual-left mirrors it (roll and yaw bounds swap sign)."""


@dataclass(frozen=True)
class ModeSpec:
    """Which points touch the ground, which points are placed and which manipulators track poses.

    ``contacts`` / ``points`` are site names (feet, knees), ``supports`` trunk sites carrying load;
    ``arms`` flags (right, left); ``joints (18,)`` the initial guess of the posture; ``torso_rpy`` the
    nominal trunk orientation; ``torso_height`` its initial height (lowered until the supports touch the
    ground when there are supports); ``balance`` whether the trunk's horizontal position is solved to put
    the centre of mass over the support polygon's centroid.
    """

    name: str
    contacts: tuple[str, ...]
    supports: tuple[str, ...]
    points: tuple[str, ...]
    arms: tuple[bool, bool]
    joints: tuple[float, ...]
    torso_rpy: tuple[float, float, float]
    torso_height: float
    balance: bool


def _joints(legs: tuple[tuple[float, float, float], ...], arms: tuple[tuple[float, float, float], ...]) -> tuple:
    return tuple(float(v) for part in (*legs, *arms) for v in part)


def _mirror_leg(leg: tuple[float, float, float]) -> tuple[float, float, float]:
    return (-leg[0], leg[1], leg[2])


def _mirror_arm(arm: tuple[float, float, float]) -> tuple[float, float, float]:
    return (arm[0], -arm[1], -arm[2])


@functools.cache
def mode_spec(mode: str) -> ModeSpec:
    """The specification of ``mode`` (one of ``MODES``)."""
    s, folded = STANCE_LEG, FOLDED_ARM
    if mode == "stance":
        return ModeSpec(
            mode, ("FR_foot", "FL_foot", "RR_foot", "RL_foot"), (), (), (False, False),
            _joints((s, s, s, s), (folded, _mirror_arm(folded))), (0.0, 0.0, 0.0), STANCE_HEIGHT, False,
        )  # fmt: skip
    if mode == "unimanual-right":
        return ModeSpec(
            mode, ("FL_foot", "RR_foot", "RL_foot"), (), (), (True, False),
            _joints((LIFTED_FRONT_LEG, s, s, s), (MANIPULATION_ARM, _mirror_arm(folded))),
            (0.0, 0.0, 0.0), STANCE_HEIGHT, True,
        )  # fmt: skip
    if mode == "unimanual-left":
        return ModeSpec(
            mode, ("FR_foot", "RR_foot", "RL_foot"), (), (), (False, True),
            _joints((s, _mirror_leg(LIFTED_FRONT_LEG), s, s), (folded, _mirror_arm(MANIPULATION_ARM))),
            (0.0, 0.0, 0.0), STANCE_HEIGHT, True,
        )  # fmt: skip
    if mode == "bimanual":
        front, hind = SITTING_FRONT_LEG, SITTING_HIND_LEG
        return ModeSpec(
            mode, ("RR_knee", "RL_knee"), ("seat_right", "seat_left"), ("RR_foot", "RL_foot"), (True, True),
            _joints((front, _mirror_leg(front), hind, _mirror_leg(hind)),
                    (MANIPULATION_ARM, _mirror_arm(MANIPULATION_ARM))),
            (0.0, BIMANUAL_PITCH, 0.0), 0.0, False,
        )  # fmt: skip
    raise ConfigError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")


def torso_envelope(mode: str) -> tuple[tuple[float, float], ...]:
    """``((low, high) roll, pitch, yaw)``: the reachable torso command per axis of a unimanual ``mode``."""
    if mode == "unimanual-right":
        return UNIMANUAL_RIGHT_TORSO_ENVELOPE
    if mode == "unimanual-left":
        (roll, pitch, yaw) = UNIMANUAL_RIGHT_TORSO_ENVELOPE
        return ((-roll[1], -roll[0]), pitch, (-yaw[1], -yaw[0]))
    raise ConfigError(f"the torso envelope is defined for the unimanual modes, got {mode!r}")


@dataclass(frozen=True)
class Keyframe:
    """One segment of a scripted transition: the targets move to this keyframe's in ``duration`` seconds.

    Targets are assembled from the nominal targets of named modes: the torso pose of ``torso``, the ground
    contacts of ``contacts``, the placed ``points`` (site names) at their positions in ``points_at``'s
    posture, manipulator joints of ``arm_posture``'s posture, and end-effector tracking where ``arms``.
    With ``joint_space`` the servos alone move all 18 joints to ``arm_posture``'s posture (no whole-body
    control: used where the contact set changes by the robot settling onto new supports).
    """

    duration: float
    torso: str
    contacts: str
    points: tuple[str, ...]
    points_at: str
    arm_posture: str
    arms: tuple[bool, bool]
    joint_space: bool = False


def _unimanual_keyframes(mode: str, seconds: float) -> list[Keyframe | Stage]:
    """stance -> unimanual: shift the torso over three feet, lift the foot, unfold, then track the gripper."""
    spec = mode_spec(mode)
    foot = "FR_foot" if spec.arms[0] else "FL_foot"
    none = (False, False)
    return [
        Keyframe(seconds, mode, "stance", (), mode, "stance", none),
        Keyframe(seconds, mode, mode, (foot,), mode, "stance", none),
        Keyframe(seconds, mode, mode, (foot,), mode, mode, none),
        Keyframe(seconds / 4, mode, mode, (), mode, mode, spec.arms),
    ]


@dataclass(frozen=True)
class Stage:
    """One segment of the stand-up from bimanual, with targets in the frame of the nominal sitting posture
    (trunk above the origin facing +x), moved onto where the robot sits when the transition starts.

    In ``duration`` seconds the ``points`` ((site name, world position) pairs) move to their positions and the
    trunk to ``torso`` (x, y, height, nose-up pitch; None: it stays), while the ground ``contacts`` (site
    names) are held where they are and the trunk ``supports`` carry load; the manipulators fold.
    """

    duration: float
    contacts: tuple[str, ...]
    points: tuple[tuple[str, tuple[float, float, float]], ...] = ()
    supports: tuple[str, ...] = ()
    torso: tuple[float, float, float, float] | None = None


FRONT_FEET_DOWN = (0.33, 0.2)
"""(x, |y|) where the front feet are put down ahead of the sitting robot (its centre of mass is at x 0.03)."""
SPLAYED_KNEE = (0.0, 0.23)
"""(x, |y|) where the hind knees are put down, splayed out beside and behind the centre of mass."""
CROUCH = (0.22, 0.12)
"""(x, height) of the trunk in the level crouch on the splayed knees and the front feet."""
LEAN = (0.02, 0.05)
"""(forward, sideways) shift of the trunk from the crouch, away from the hind leg about to lift, that puts the
centre of mass well inside the three remaining supports."""
TUCKED_HIND_FOOT = (0.0, 0.127)
"""(x, |y|) where each hind foot is put down under its hip, knee pointing back as in stance."""


def _stand_up_stages(seconds: float) -> list[Stage]:
    """bimanual -> crouch on four feet, each step statically stable (centre of mass over the support).

    Sitting, the centre of mass lies between the trunk's rear corners and the hind knees, and the hind hips
    are 4 cm up: too low for the legs to swing under the body. So: put the front feet down ahead (the seat
    and the front feet carry the robot), lift the hind knees and put them down splayed out beside the centre
    of mass, push up into a level crouch on the knees and front feet, then for one hind leg at a time lean
    away from it onto the other three supports, lift its knee, swing it back and out around the hip and put
    its foot down under the hip. The last keyframe (stance) stands up on the four feet.
    """
    knees, seats, front = ("RR_knee", "RL_knee"), ("seat_right", "seat_left"), ("FR_foot", "FL_foot")
    (fx, fy), (kx, ky), (hx, hy) = FRONT_FEET_DOWN, SPLAYED_KNEE, TUCKED_HIND_FOOT
    (cx, cz), (ax, ay) = CROUCH, LEAN
    hip_x = cx - 0.1881

    def pair(
        names: tuple[str, str], x: float, y: float, z: float
    ) -> tuple[tuple[str, tuple[float, float, float]], ...]:
        return ((names[0], (x, -y, z)), (names[1], (x, y, z)))

    stages = [
        Stage(seconds, knees, pair(front, fx, fy, 0.06), seats),
        Stage(seconds / 2, knees, pair(front, fx, fy, 0.02), seats),
        Stage(0.6 * seconds, front, pair(knees, 0.095, 0.127, 0.052), seats),
        Stage(seconds, front, pair(knees, kx, ky, 0.05), seats),
        Stage(seconds / 2, front, pair(knees, kx, ky, 0.017), seats),
        Stage(1.5 * seconds, knees + front, torso=(cx, 0.0, cz, 0.0)),
    ]
    for side, knee, foot, holds in ((-1.0, "RR_knee", "RR_foot", "RL_knee"), (1.0, "RL_knee", "RL_foot", "RR_foot")):
        contacts = (holds, *front)
        stages += [
            Stage(0.8 * seconds, (knee, *contacts), torso=(cx + ax, -side * ay, cz, 0.0)),
            Stage(seconds / 2, contacts, ((knee, (kx, side * ky, 0.06)),)),
            Stage(0.6 * seconds, contacts, ((knee, (hip_x, side * 0.30, 0.10)),)),
            Stage(0.6 * seconds, contacts, ((knee, (hip_x - 0.12, side * 0.25, 0.10)),)),
            Stage(0.6 * seconds, contacts, ((foot, (hx, side * hy, 0.06)),)),
            Stage(seconds / 2, contacts, ((foot, (hx, side * hy, 0.02)),)),
        ]
    return stages


def transition_keyframes(start: str, goal: str, seconds: float) -> list[Keyframe | Stage]:
    """The scripted keyframes from mode ``start`` to mode ``goal`` (through stance when neither is stance)."""
    for name in (start, goal):
        mode_spec(name)
    if start == goal:
        return []
    none = (False, False)
    if start != "stance" and goal != "stance":
        return transition_keyframes(start, "stance", seconds) + transition_keyframes("stance", goal, seconds)
    if start == "bimanual":
        return [*_stand_up_stages(seconds), Keyframe(1.5 * seconds, "stance", "stance", (), "stance", "stance", none)]
    if goal == "bimanual":
        both = (True, True)
        return [
            Keyframe(2.5 * seconds, "bimanual", "bimanual", (), "bimanual", "bimanual", both, joint_space=True),
            Keyframe(seconds, "bimanual", "bimanual", ("RR_foot", "RL_foot"), "bimanual", "bimanual", both),
        ]
    if start == "stance":
        return _unimanual_keyframes(goal, seconds)
    spec = mode_spec(start)
    foot = "FR_foot" if spec.arms[0] else "FL_foot"
    return [
        Keyframe(seconds, start, start, (foot,), start, "stance", none),
        Keyframe(seconds, start, start, (foot,), "stance", "stance", none),
        Keyframe(seconds, "stance", "stance", (), "stance", "stance", none),
    ]
