"""What the teleop loop drives: the :class:`Robot` interface, the simulation adapter and a kinematic stand-in.

Observations use the env's format: ``{"images": {view: (H, W, 3) uint8}, "proprio": {"body": (6,),
"eef": (12,), "eef_to_body": (12,), "gripper": (2,)}, "other": {...}}``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from human2locoman import geometry
from human2locoman.contract import BODY, COMMAND_DIM, EEFS, GRIPPERS
from human2locoman.embodiments import Embodiment
from human2locoman.errors import ConfigError

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv

Observation = dict[str, Any]
STANDING_RESET = np.array(
    [0, 0, 0.28, 0, 0, 0, 0.25, -0.1, 0.1, 0, 0, 0, 0.25, 0.1, 0.1, 0, 0, 0, 1.0, 1.0], dtype=float
)
"""A plausible reset command (torso at standing height, both end effectors ahead of it, grippers half open)."""


class Robot(Protocol):
    """A robot (or human embodiment) under teleoperation, stepped once per loop tick."""

    def reset(self, seed: int) -> Observation:
        """Go to a (randomised) reset pose; returns the first observation."""
        ...

    def default_command(self) -> np.ndarray:
        """``(20,)`` the command that holds the reset pose: the mapping's ``p0``."""
        ...

    def step(self, command: np.ndarray, *, images: bool = True) -> Observation:
        """Track ``command (20,)`` for one tick (or keep the previous one if it is unsafe); the new observation.

        ``images=False`` tells the robot the caller will not look at this observation's images: a robot that
        renders them (the simulation) may leave ``images`` empty; one that receives them anyway ignores it."""
        ...

    def accepted_command(self) -> np.ndarray:
        """``(20,)`` the command the robot tracks now: the last one its safety checks accepted."""
        ...

    def close(self) -> None: ...


class EnvRobot:
    """:class:`Robot` over the simulation env (``sim.env.H2LEnv``): its agent runs the safety checks, the
    smoothing and the whole-body controller on every command and reports the command it accepted.

    ``object_poses``: ``{name: (6,) xyz + rpy}`` where each reset places the task's free objects (a task's
    ``EpisodePlan.object_poses``; empty: where the scene put them)."""

    def __init__(self, env: H2LEnv, object_poses: dict[str, np.ndarray] | None = None) -> None:
        self.env = env
        self.object_poses = dict(object_poses or {})

    def reset(self, seed: int) -> Observation:
        observation, _ = self.env.reset(seed=seed, options={"object_poses": self.object_poses})
        return dict(observation)

    def default_command(self) -> np.ndarray:
        return np.asarray(self.env.default_command(), dtype=np.float64)

    def step(self, command: np.ndarray, *, images: bool = True) -> Observation:
        observation, *_ = self.env.step(command, images=images)
        return dict(observation)

    def accepted_command(self) -> np.ndarray:
        return np.array(self.env.agent.accepted_command(), dtype=np.float64)

    def close(self) -> None:
        self.env.close()


class KinematicRobot:
    """A stand-in that reaches every command at once and shows flat grey images (dry runs of an XR setup,
    tests, benchmarks). Its reset pose is ``reset_command``; views are ``image_size`` (main) and half as wide
    (wrist)."""

    def __init__(
        self,
        embodiment: Embodiment,
        reset_command: np.ndarray = STANDING_RESET,
        image_size: tuple[int, int] = (48, 128),
    ) -> None:
        command = np.asarray(reset_command, dtype=np.float64)
        if command.shape != (COMMAND_DIM,) or not np.all(np.isfinite(command)):
            raise ConfigError(f"reset command must be {COMMAND_DIM} finite values, got shape {command.shape}")
        height, width = image_size
        if height <= 0 or width <= 0:
            raise ConfigError(f"image size must be positive, got {image_size}")
        self.embodiment = embodiment
        self._reset_command = command.copy()
        self._command = command.copy()
        self._images = {
            view: np.full((height, width if view == "main" else width // 2, 3), 127, dtype=np.uint8)
            for view in embodiment.images
        }

    def reset(self, seed: int) -> Observation:
        self._command = self._reset_command.copy()
        return self._observation()

    def default_command(self) -> np.ndarray:
        return self._reset_command.copy()

    def step(self, command: np.ndarray, *, images: bool = True) -> Observation:
        self._command = np.asarray(command, dtype=np.float64).copy()
        return self._observation()

    def accepted_command(self) -> np.ndarray:
        return self._command.copy()

    def close(self) -> None:
        """Nothing to release."""

    def _observation(self) -> Observation:
        body, eef = self._command[BODY], self._command[EEFS]
        other = {} if self.embodiment.body == "human" else {"joint_pos": np.zeros(18), "joint_vel": np.zeros(18)}
        return {
            "images": self._images,
            "proprio": {
                "body": body,
                "eef": eef,
                "eef_to_body": geometry.eef_to_body(body, eef),
                "gripper": self._command[GRIPPERS],
            },
            "other": other,
        }
