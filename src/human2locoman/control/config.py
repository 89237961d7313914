"""Typed, validated settings of the whole-body controller, the safety filter and the target smoother."""

from __future__ import annotations

from dataclasses import dataclass, field

from human2locoman.config import check


@dataclass(frozen=True)
class ControllerConfig:
    """Whole-body controller settings.

    The kinematics + QP run every ``decimation`` physics steps (400 Hz / decimation); the joint PD runs in
    the MuJoCo position servos at every physics step with the last feed-forward torque.
    """

    decimation: int = 4
    friction: float = 0.6
    min_normal_force: float = 1.0
    max_normal_force: float = 150.0
    base_accel_weight: float = 10.0
    force_weight: float = 1e-3
    base_kp_linear: float = 200.0
    base_kd_linear: float = 25.0
    base_kp_angular: float = 300.0
    base_kd_angular: float = 30.0
    ik_damping: float = 1e-3
    max_joint_step: float = 0.3

    def __post_init__(self) -> None:
        check(self.decimation >= 1, f"controller.decimation must be >= 1, got {self.decimation}")
        check(0.0 < self.friction <= 2.0, f"controller.friction must be in (0, 2], got {self.friction}")
        check(
            0.0 <= self.min_normal_force < self.max_normal_force,
            "controller.min_normal_force must be >= 0 and below controller.max_normal_force",
        )
        for name in ("base_accel_weight", "force_weight", "ik_damping", "max_joint_step"):
            check(getattr(self, name) > 0.0, f"controller.{name} must be > 0")
        for name in ("base_kp_linear", "base_kd_linear", "base_kp_angular", "base_kd_angular"):
            check(getattr(self, name) >= 0.0, f"controller.{name} must be >= 0")


@dataclass(frozen=True)
class SafetyConfig:
    """Thresholds of the target safety checks (paper Sec. III-B, reference values)."""

    manipulability_threshold: float = 0.0026
    gripper_clearance: float = 0.011
    foot_clearance: float = 0.006
    knee_clearance: float = 0.014
    joint_limit_margin: float = 0.0
    ik_iterations: int = 30
    ik_tolerance: float = 2e-3

    def __post_init__(self) -> None:
        for name in ("manipulability_threshold", "gripper_clearance", "foot_clearance", "knee_clearance"):
            check(getattr(self, name) >= 0.0, f"safety.{name} must be >= 0")
        check(self.joint_limit_margin >= 0.0, "safety.joint_limit_margin must be >= 0")
        check(self.ik_iterations >= 1, "safety.ik_iterations must be >= 1")
        check(self.ik_tolerance > 0.0, "safety.ik_tolerance must be > 0")


@dataclass(frozen=True)
class SmoothingConfig:
    """Bounded-speed approach of a new target: metres/s, radians/s, gripper radians/s."""

    max_linear_speed: float = 0.3
    max_angular_speed: float = 1.0
    max_gripper_speed: float = 6.0

    def __post_init__(self) -> None:
        for name in ("max_linear_speed", "max_angular_speed", "max_gripper_speed"):
            check(getattr(self, name) > 0.0, f"smoothing.{name} must be > 0")


@dataclass(frozen=True)
class RobotConfig:
    """Everything ``LocoManRobot`` needs; ``prefix`` is prepended to every robot name in the model."""

    prefix: str = ""
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    smoothing: SmoothingConfig = field(default_factory=SmoothingConfig)
    settle_seconds: float = 0.25
    transition_seconds: float = 1.0

    def __post_init__(self) -> None:
        check(self.settle_seconds >= 0.0, "robot.settle_seconds must be >= 0")
        check(self.transition_seconds > 0.0, "robot.transition_seconds must be > 0")
