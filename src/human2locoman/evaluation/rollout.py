"""One closed-loop rollout: a checkpoint's policy drives the simulated LocoMan through one seeded task episode.

Per rollout: the task samples the episode's placements from the seed; the env resets with them (the
same seed randomises the robot's reset pose); a synchronous ``PolicyRunner`` (inference inside the tick,
so a seed gives one result) ticks up to ``max_steps`` while the task's substep monitor scores every step;
the rollout ends early once every substep is done (``stop_on_success``) or the episode is lost (``stop_on_loss``).

Splits: ``id`` uses the task's ``robot`` object set (the objects of the robot demonstrations), ``ood`` its
``ood`` set; ``select`` (choosing a checkpoint, ``evaluation.selection``) the ``robot`` set on seeds of its own.
Rollout seeds derive from the evaluation's base seed, the split and the rollout's index only, so every
checkpoint meets the same episodes and no split shares a seed stream with another.

Heavy modules (torch, mujoco) are imported inside :class:`RolloutSession`, so worker processes can set
``MUJOCO_GL`` before mujoco loads.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from human2locoman.contract import MODES
from human2locoman.errors import ConfigError

if TYPE_CHECKING:
    from human2locoman.sim.env import H2LEnv
    from human2locoman.tasks.base import TaskResult

SPLITS = {"id": "robot", "ood": "ood"}
"""Evaluation split -> the task's object set."""
SELECT = "select"
"""The split that checkpoints are chosen on: in distribution, on seeds disjoint from ``id``'s."""
OBJECT_SETS = {**SPLITS, SELECT: "robot"}
SPLIT_CODES = {"id": 0, "ood": 1, SELECT: 2}


def rollout_seeds(base_seed: int, split: str, count: int) -> list[int]:
    """``count`` rollout seeds of ``split``, a pure function of ``(base_seed, split)``; the first ``n`` do not
    depend on ``count``."""
    if split not in SPLIT_CODES:
        raise ConfigError(f"unknown split {split!r} (known: {', '.join(SPLIT_CODES)})")
    state = np.random.SeedSequence([base_seed, SPLIT_CODES[split]]).generate_state(max(count, 1), dtype=np.uint32)
    return [int(s) for s in state[:count]]


@dataclass(frozen=True)
class RolloutConfig:
    """How rollouts run: ``task`` in ``mode`` at ``fps`` for at most ``max_steps`` control steps; the runner
    re-plans every ``replan_every`` steps (None: the checkpoint's own, ``pretrained.replan_every_of``) with optional
    temporal ensembling ``ensemble_decay``; a rollout ends once every substep is done (``stop_on_success``) or once
    the task says it can no longer succeed (``stop_on_loss``, ``Task.lost``: a failure either way, and far fewer
    steps than running a lost episode to the limit); ``task_config``: a task YAML instead of the bundled one."""

    task: str = "toy_collection"
    mode: str = "unimanual-right"
    fps: float = 30.0
    max_steps: int = 360
    replan_every: int | None = None
    ensemble_decay: float | None = None
    stop_on_success: bool = True
    stop_on_loss: bool = True
    task_config: Path | None = None
    device: str = "cpu"

    def __post_init__(self) -> None:
        from human2locoman.tasks.registry import load_config

        load_config(self.task, self.task_config)  # an unknown task or unreadable config fails here, in one line
        if self.mode not in MODES:
            raise ConfigError(f"--mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise ConfigError(f"--fps must be positive, got {self.fps}")
        if self.max_steps < 1:
            raise ConfigError(f"--max-steps must be >= 1, got {self.max_steps}")
        if self.replan_every is not None and self.replan_every < 1:
            raise ConfigError(f"--replan must be >= 1, got {self.replan_every}")
        if self.ensemble_decay is not None and not (np.isfinite(self.ensemble_decay) and self.ensemble_decay >= 0):
            raise ConfigError(f"--ensemble must be >= 0, got {self.ensemble_decay}")


@dataclass(frozen=True)
class RolloutJob:
    """One rollout to run: checkpoint ``path`` (shown as ``label``), split, index in the split, seed, and
    where to write its video and its Rerun recording (None: none)."""

    label: str
    path: Path
    split: str
    index: int
    seed: int
    video: Path | None = None
    rerun: Path | None = None


@dataclass(frozen=True)
class RolloutRecord:
    """The outcome of one rollout. ``completed_at[i]``: the control step at which substep ``i`` was done
    (None: never); substeps latch in order, so these steps are the per-substep flags over time."""

    label: str
    split: str
    index: int
    seed: int
    substeps: tuple[str, ...]
    completed_at: tuple[int | None, ...]
    steps: int
    explanation: str
    video: str | None = None
    seconds: float = 0.0

    @classmethod
    def from_result(cls, job: RolloutJob, result: TaskResult, seconds: float = 0.0) -> RolloutRecord:
        """From the task's result (``flags (T, S)``)."""
        flags = np.asarray(result.flags, dtype=bool).reshape(-1, len(result.substeps))
        completed = tuple(int(np.argmax(flags[:, i])) if flags[:, i].any() else None for i in range(flags.shape[1]))
        video = None if job.video is None else job.video.name
        return cls(job.label, job.split, job.index, job.seed, tuple(result.substeps), completed, len(flags),
                   result.explanation, video, seconds)  # fmt: skip

    @property
    def done(self) -> tuple[bool, ...]:
        return tuple(step is not None for step in self.completed_at)

    @property
    def success(self) -> bool:
        return all(self.done)

    @property
    def score(self) -> int:
        """The paper's task score: one point per completed substep, one more for completing the task."""
        return sum(self.done) + int(self.success)

    @property
    def max_score(self) -> int:
        return len(self.substeps) + 1

    def flags(self) -> np.ndarray:
        """``(steps, S)`` bool: whether each substep was done by each step."""
        steps = np.arange(self.steps)[:, None]
        latched = np.array([self.steps if s is None else s for s in self.completed_at])[None, :]
        return steps >= latched

    def to_dict(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "split": self.split,
            "index": self.index,
            "seed": self.seed,
            "success": self.success,
            "score": self.score,
            "substeps": dict(zip(self.substeps, self.completed_at, strict=True)),
            "steps": self.steps,
            "explanation": self.explanation,
            "video": self.video,
            "seconds": round(self.seconds, 3),
        }


@dataclass
class RolloutOutcome:
    """The task's result and, when asked, after every step: the ``(H, W, 3)`` third-person frame, the ``(20,)``
    command sent and the robot's proprio (``body``, ``eef``, ``eef_to_body``, ``gripper``)."""

    result: TaskResult
    frames: list[np.ndarray]
    commands: list[np.ndarray] = field(default_factory=list)
    proprio: list[dict[str, np.ndarray]] = field(default_factory=list)


class RolloutSession:
    """Everything one process needs for rollouts: an env per object set and a policy per checkpoint, each
    built on first use and kept."""

    def __init__(self, config: RolloutConfig) -> None:
        self.config = config
        self._scenes: dict[str, tuple[Any, Any]] = {}
        self._policies: dict[Path, tuple[Any, Any, int]] = {}

    def run(self, job: RolloutJob, record_frames: bool = False) -> RolloutOutcome:
        """The rollout of ``job``; ``record_frames`` renders the third-person view after every step (and keeps the
        commands and proprio)."""
        task, env = self._scene(OBJECT_SETS[job.split])
        policy, embodiment, replan_every = self._policy(job.path)
        return closed_loop(task, env, policy, embodiment, job.seed, self.config, replan_every, record_frames)

    def close(self) -> None:
        for _, env in self._scenes.values():
            env.close()
        self._scenes.clear()

    def _scene(self, object_set: str) -> tuple[Any, Any]:
        if object_set not in self._scenes:
            from human2locoman.sim.env import EnvConfig, H2LEnv
            from human2locoman.tasks.registry import make_task

            c = self.config
            task = make_task(c.task, "locoman", c.mode, object_set, c.task_config)
            env = H2LEnv(EnvConfig.quick("locoman", c.mode, fps=c.fps, objects=task.objects()))  # type: ignore[arg-type]
            self._scenes[object_set] = (task, env)
        return self._scenes[object_set]

    def _policy(self, path: Path) -> tuple[Any, Any, int]:
        if path not in self._policies:
            self._policies[path] = load_inference(path, self.config.mode, self.config.device)
        return self._policies[path]


def closed_loop(
    task: Any,
    env: H2LEnv,
    policy: Any,
    embodiment: Any,
    seed: int,
    config: RolloutConfig,
    replan_every: int,
    record_frames: bool = False,
) -> RolloutOutcome:
    """One seeded episode of ``task`` in ``env``, driven by ``policy`` (a ``ChunkPolicy``) through a synchronous
    ``PolicyRunner`` that re-plans every ``config.replan_every`` steps (None: ``replan_every``, the policy's
    own), scored by the task's substep monitor after every step."""
    from human2locoman.deploy.runner import PolicyRunner, RunnerConfig
    from human2locoman.teleop.robots import EnvRobot

    plan = task.sample_episode(seed)
    robot = EnvRobot(env, plan.object_poses)  # the env is the caller's: not closed here
    replan = config.replan_every or replan_every
    runner_config = RunnerConfig(
        fps=config.fps, replan_every=replan, ensemble_decay=config.ensemble_decay, background=False
    )
    runner = PolicyRunner(policy, robot, embodiment, runner_config)
    monitor = task.monitor()
    frames: list[np.ndarray] = []
    commands: list[np.ndarray] = []
    proprio: list[dict[str, np.ndarray]] = []
    lost: str | None = None
    try:
        runner.reset(seed)
        for _ in range(config.max_steps):
            command = runner.tick()
            done = monitor.update(*task.conditions(env, plan))
            if record_frames:
                frames.append(env.render())
                commands.append(command)
                proprio.append(dict((runner.observation or {})["proprio"]))
            if config.stop_on_success and done.all():
                break
            lost = task.lost(env, plan) if config.stop_on_loss else None
            if lost is not None:
                break
    finally:
        runner.close()
    result = monitor.result()
    if lost is not None:
        result = replace(result, explanation=f"{result.explanation}; ended early: {lost}")
    return RolloutOutcome(result, frames, commands, proprio)


def robot_embodiment_name(mode: str) -> str:
    """The LocoMan embodiment of ``mode`` (e.g. ``locoman_unimanual_right``)."""
    from human2locoman.embodiments import default_registry

    return default_registry().find("locoman", mode).name


def check_checkpoint(path: Path, mode: str) -> Any:
    """The checkpoint's metadata after checking it can drive the robot in ``mode`` (one-line errors)."""
    from human2locoman.policy.pretrained import read_meta

    meta = read_meta(path)
    name = robot_embodiment_name(mode)
    if name not in meta.embodiments:
        raise ConfigError(f"--checkpoint {path}: trained for {sorted(meta.embodiments)}, not {name} (--mode {mode})")
    return meta


def load_inference(path: Path, mode: str, device: str = "cpu") -> tuple[Any, Any, int]:
    """``(InferencePolicy, Embodiment, steps per plan)`` of the checkpoint's robot embodiment for ``mode``; the
    last is the checkpoint's own re-planning interval (``pretrained.replan_every_of``)."""
    from human2locoman.policy.inference import InferencePolicy
    from human2locoman.policy.pretrained import replan_every_of

    meta = check_checkpoint(path, mode)
    inference = InferencePolicy.from_checkpoint(path, robot_embodiment_name(mode), device)
    return inference, inference.embodiment, replan_every_of(meta)
