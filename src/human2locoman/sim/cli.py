"""``h2l sim view``: look at an embodiment doing a scripted motion, live or as files.

With a display (``DISPLAY`` set) and no ``--out`` it opens the MuJoCo passive viewer; otherwise it writes
``DIR/view_<body>_<mode>.mp4`` (third-person) and ``DIR/view_<body>_<mode>_cameras.png`` (every camera
at a few moments). Motions: the human reaches for a cube on a table, pinches it, lifts, carries and
releases it with each active hand; the robot makes its mode transition from standing (unimanual modes)
and then sweeps its torso and end effectors while opening and closing its grippers.
"""

from __future__ import annotations

import argparse
import logging
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from human2locoman import geometry, outdir
from human2locoman.contract import (
    BODY_RPY,
    EEF,
    EEF_POSITION,
    GRIPPER,
    GRIPPER_CLOSED,
    GRIPPER_OPEN,
    HANDS,
    MODES,
    active_hands,
    check_mode,
)
from human2locoman.errors import ConfigError

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv

LOG = logging.getLogger(__name__)
SHEET_SAMPLES = 4
CUBE_HALF = 0.02
Motion = Callable[[float], np.ndarray]


def register(subparsers: Any) -> None:
    """Add ``sim view``."""
    sim = subparsers.add_parser("sim", help="the MuJoCo simulation")
    commands = sim.add_subparsers(dest="sim_command", metavar="COMMAND", required=True)
    view = commands.add_parser("view", help="watch an embodiment (viewer, or mp4 + camera contact sheet)")
    view.add_argument("--embodiment", choices=("locoman", "human"), default="locoman")
    view.add_argument("--mode", choices=MODES, default="unimanual-right")
    view.add_argument("--seconds", type=float, default=6.0, help="length of the scripted motion")
    view.add_argument("--out", type=Path, default=None, help="write files here instead of opening the viewer")
    view.add_argument("--preset", choices=("quick", "full"), default="quick", help="image sizes and effects")
    view.add_argument("--seed", type=int, default=0, help="reset randomisation")
    view.set_defaults(func=view_command)


def view_command(args: argparse.Namespace) -> int:
    if not (np.isfinite(args.seconds) and args.seconds > 0):
        raise ConfigError(f"--seconds must be positive, got {args.seconds}")
    files = args.out is not None or not os.environ.get("DISPLAY")
    out = outdir.prepare(args.out or Path("h2l_sim_view")) if files else None
    from human2locoman.sim.env import EnvConfig, H2LEnv

    make = EnvConfig.full if args.preset == "full" else EnvConfig.quick
    objects = human_objects(args.mode) if args.embodiment == "human" else ()
    env = H2LEnv(make(args.embodiment, args.mode, objects=objects))
    try:
        env.reset(seed=args.seed)
        motion = human_motion(env, args.seconds) if args.embodiment == "human" else robot_motion(env)
        if out is None:
            run_viewer(env, motion, args.seconds)
        else:
            video, sheet = record(env, motion, args.seconds, out, f"view_{args.embodiment}_{args.mode}")
            LOG.info("wrote %s", video)
            LOG.info("wrote %s", sheet)
    finally:
        env.close()
    return 0


def human_objects(mode: str) -> tuple[Any, ...]:
    """A table in front of the human and one small cube per active hand."""
    from human2locoman.sim.scene import ObjectSpec

    table = ObjectSpec("table", "box", (0.3, 0.45, 0.375), (0.6, 0.0, 0.375), fixed=True, rgba=(0.55, 0.4, 0.3, 1))
    cubes = {
        "right": ObjectSpec("cube_right", "box", (CUBE_HALF,) * 3, (0.45, -0.15, 0.77), mass=0.05),
        "left": ObjectSpec(
            "cube_left", "box", (CUBE_HALF,) * 3, (0.45, 0.15, 0.77), mass=0.05, rgba=(0.2, 0.4, 0.8, 1)
        ),
    }
    return (table, *(cubes[hand] for hand in active_hands(check_mode(mode))))


def human_motion(env: H2LEnv, seconds: float) -> Motion:
    """Reach, pinch, lift, carry and release each cube; the head looks down a little meanwhile."""
    from human2locoman.sim.human import HumanDemonstrator

    human = env.agent
    if not isinstance(human, HumanDemonstrator):
        raise ConfigError(f"the human's motion needs the simulated human, not {type(human).__name__}")
    rest = env.default_command()
    # above (open), down (open), pinch, hold the pinch, lift, carry, release, back to rest
    grips = [GRIPPER_OPEN] * 2 + [GRIPPER_CLOSED] * 4 + [GRIPPER_OPEN] * 2
    keys = [rest.copy() for _ in grips]
    for hand in env.active_arms:
        cube = env.object_pose(f"cube_{hand}")[:3]
        grasp = cube - human.pinch_point(hand, 2 * CUBE_HALF)
        lift = grasp + np.array([0.0, 0.0, 0.12])
        carry = lift + np.array([0.05, 0.08 if hand == "right" else -0.08, 0.0])
        wrists = [lift, grasp, grasp, grasp, lift, carry, carry, rest[EEF_POSITION[hand]]]
        for key, wrist, grip in zip(keys, wrists, grips, strict=True):
            key[EEF[hand]] = [*wrist, 0.0, 0.0, 0.0]
            key[GRIPPER[hand]] = grip
    for key in keys[1:7]:
        key[4] += 0.15
    return keyframe_motion([rest, *keys], seconds)


def robot_motion(env: H2LEnv) -> Motion:
    """Unimanual: stand on four legs and shift onto three (the scripted transition), then sweep."""
    from human2locoman.sim.robot import LocoManRobot

    robot = env.agent
    if not isinstance(robot, LocoManRobot):
        raise ConfigError(f"the robot's motion needs LocoMan, not {type(robot).__name__}")
    if env.config.mode != "bimanual":
        robot.reset("stance")
        robot.transition(env.config.mode)
    return RobotSweep(robot, env.config.mode, env.active_arms)


class RobotSweep:
    """After any transition: torso roll/pitch/yaw and active end-effector circles around the nominal
    command, grippers opening and closing; amplitudes ease in over the first second."""

    def __init__(self, robot: Any, mode: str, active_arms: tuple[str, ...]) -> None:
        self.robot = robot
        self.mode = mode
        self.hands = [hand for hand in HANDS if hand in active_arms]
        self._start: float | None = None

    def __call__(self, t: float) -> np.ndarray:
        command = np.asarray(self.robot.default_command(), dtype=np.float64).copy()
        if self.robot.in_transition:
            return command
        if self._start is None:
            self._start = t
        u = t - self._start
        ease = min(1.0, u)
        if self.mode != "bimanual":
            command[BODY_RPY] += ease * np.array(
                [0.1 * np.sin(1.3 * u), 0.08 * np.sin(0.9 * u), 0.15 * np.sin(0.7 * u)]
            )
        for hand in self.hands:
            circle = np.array([np.sin(2.0 * u), np.cos(2.0 * u) - 1.0, np.sin(u)])
            command[EEF_POSITION[hand]] += ease * 0.03 * circle
            command[GRIPPER[hand]] = 0.9 - 0.85 * np.cos(1.5 * u)
        return command


def keyframe_motion(keys: list[np.ndarray], seconds: float) -> Motion:
    """Evenly timed keyframe commands over ``seconds``, eased; poses blend by lerp (xyz) and slerp (rpy)."""

    def command(t: float) -> np.ndarray:
        position = np.clip(t / seconds, 0.0, 1.0) * (len(keys) - 1)
        index = min(int(position), len(keys) - 2)
        s = position - index
        return blend_commands(keys[index], keys[index + 1], s * s * (3.0 - 2.0 * s))

    return command


def blend_commands(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    """``(20,)`` between commands ``a`` (s = 0) and ``b`` (s = 1)."""
    out = a + s * (b - a)
    for start in (0, 6, 12):
        rotations = geometry.slerp(
            geometry.rpy_to_quat(a[start + 3 : start + 6]), geometry.rpy_to_quat(b[start + 3 : start + 6]), s
        )
        out[start + 3 : start + 6] = geometry.quat_to_rpy(rotations)
    return out


def record(env: H2LEnv, motion: Motion, seconds: float, out: Path, stem: str) -> tuple[Path, Path]:
    """Run ``motion``; write the third-person mp4 and the contact sheet of every camera."""
    from human2locoman.sim.cameras import WRIST_CAMERAS
    from human2locoman.sim.video import Mp4Writer, contact_sheet, write_png

    steps = max(1, round(seconds * env.config.fps))
    sample_at = set(np.linspace(0, steps - 1, min(SHEET_SAMPLES, steps)).round().astype(int).tolist())
    wrists = [arm for arm, camera in WRIST_CAMERAS.items() if camera in env.cameras.camera_names()]
    rows: dict[str, list[np.ndarray]] = {"main": [], **{f"{arm}_wrist": [] for arm in wrists}, "third_person": []}
    captions = []
    with Mp4Writer(out / f"{stem}.mp4", env.config.fps) as video:
        for k in range(steps):
            env.step(motion(k / env.config.fps))
            frame = env.render()
            video.append(frame)
            if k in sample_at:
                rows["main"].append(env.cameras.main(env.data))
                for arm in wrists:
                    rows[f"{arm}_wrist"].append(env.cameras.wrist(env.data, arm))
                rows["third_person"].append(frame)
                captions.append(f"t={k / env.config.fps:.1f}s")
    sheet = write_png(out / f"{stem}_cameras.png", contact_sheet(rows, captions))
    return video.path, sheet


def run_viewer(env: H2LEnv, motion: Motion, seconds: float) -> None:
    """The passive MuJoCo viewer, in real time, looping the motion until the window closes."""
    import mujoco.viewer

    with mujoco.viewer.launch_passive(env.model, env.data) as viewer:
        start = time.monotonic()
        steps = 0
        while viewer.is_running():
            env.step(motion((steps / env.config.fps) % seconds))
            steps += 1
            viewer.sync()
            ahead = start + steps / env.config.fps - time.monotonic()
            if ahead > 0:
                time.sleep(ahead)
