"""Scripted dataset generation: demonstrations through the teleoperation path, recorded in the official schema.

One episode (:func:`run_episode`): sample the task's placements from the seed, reset the env with them,
build the scripted operator, then per step ``XR frame -> unified frame -> mapping (eq. 1 for the robot,
eq. 3 for the human) -> EnvRobot (safety, smoothing, controller) -> recorder``, as ``TeleopLoop.tick``
does, while the task's substep monitor scores it.

A dataset (:func:`collect`): seeds ``seed, seed + 1, ...`` run in worker processes, which stage their files
in ``out/.stage`` and die with the parent; the parent alone writes into ``out`` (``episode_{n}.hdf5``,
numbering continues after the last episode): it moves each episode into place, then appends the seed's line
to ``out/collect_log.jsonl`` (fsynced), so a rerun skips seeds already tried. A crash at any point leaves
the log and the episodes agreeing on the next run (:func:`tried_seeds`). Failed demonstrations are
discarded unless ``keep_failures`` (then they go to ``out/failed/``). With ``action_noise`` the robot executes
perturbed commands and the episode records the clean ones (:class:`CommandNoise`, DART).
"""

from __future__ import annotations

import ctypes
import json
import logging
import multiprocessing as mp
import os
import shutil
import signal
import sys
from collections.abc import Generator
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from human2locoman import atomic
from human2locoman.contract import EEF_POSITION
from human2locoman.data import schema
from human2locoman.data.episode import attr_text, list_episodes, next_episode_path, open_hdf5
from human2locoman.errors import ConfigError, DataError
from human2locoman.tasks.base import TaskResult
from human2locoman.teleop.robots import EnvRobot

LOG = logging.getLogger(__name__)
LOG_FILE = "collect_log.jsonl"
DATASETS_FILE = "datasets.yaml"
FAILED_DIR = "failed"
STAGE_DIR = ".stage"
"""Where workers stage episodes before the parent moves them into place; ``.stage*`` folders are left by
killed runs and removed by the next."""
PR_SET_PDEATHSIG = 1
"""Linux ``prctl`` option: the signal a process gets when its parent dies."""
MAX_TRIES_FACTOR = 3
"""At most this many seeds per requested episode are tried before giving up ..."""
NOISY_TRIES_FACTOR = 10
"""... or this many under ``action_noise``: the 1 cm DART noise keeps 40-48 % of the unimanual toy-collection
demonstrations and 18 % of the bimanual ones (32 of 180 seeds), short of a 60-demonstration set at 3 tries."""
MAX_ACTION_NOISE = 0.05
"""The largest ``--action-noise`` accepted, metres."""
NOISE_CORRELATION_S = 0.5
"""Correlation time of the command noise: slow drifts the controller follows, not jitter it filters out."""


@dataclass(frozen=True)
class CollectConfig:
    """What to generate: ``episodes`` successful demonstrations of ``task`` for ``body`` in ``mode``."""

    task: str = "toy_collection"
    body: str = "human"
    mode: str = "unimanual-right"
    episodes: int = 1
    out: Path = Path("episodes")
    seed: int = 0
    workers: int = 1
    object_set: str | None = None
    fps: float = 30.0
    full_resolution: bool = False
    keep_failures: bool = False
    action_noise: float = 0.0
    compress: bool = True
    task_config: Path | None = None
    progress: bool = True

    def __post_init__(self) -> None:
        if self.body not in ("human", "locoman"):
            raise ConfigError(f"--embodiment must be human or locoman, got {self.body!r}")
        if self.episodes < 1:
            raise ConfigError(f"--episodes must be >= 1, got {self.episodes}")
        if self.workers < 1:
            raise ConfigError(f"--workers must be >= 1, got {self.workers}")
        if self.seed < 0:
            raise ConfigError(f"--seed must be >= 0, got {self.seed}")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise ConfigError(f"--fps must be positive, got {self.fps}")
        if not (np.isfinite(self.action_noise) and 0.0 <= self.action_noise <= MAX_ACTION_NOISE):
            raise ConfigError(f"--action-noise must be in [0, {MAX_ACTION_NOISE}] m, got {self.action_noise}")

    @property
    def tries_per_episode(self) -> int:
        """Seeds tried per requested episode before giving up (more under the DART noise, which fails more)."""
        return NOISY_TRIES_FACTOR if self.action_noise > 0 else MAX_TRIES_FACTOR


class CommandNoise:
    """Smooth noise on the active end effectors' position targets (DART: the robot executes the perturbed
    command, the episode records the operator's clean one, so a policy sees states off the nominal path
    labelled with the way back).

    Per arm, an Ornstein-Uhlenbeck process of stationary standard deviation ``std`` metres per axis and
    correlation time ``NOISE_CORRELATION_S``, drawn from ``seed``; :meth:`__call__` perturbs one ``(20,)``
    command per control step.
    """

    def __init__(self, std: float, arms: tuple[str, ...], fps: float, seed: int) -> None:
        self.std, self.decay = std, float(np.exp(-1.0 / (NOISE_CORRELATION_S * fps)))
        self.slices = [EEF_POSITION[arm] for arm in arms]
        self.rng = np.random.default_rng([seed, 0xDA27])
        self.state = self.rng.normal(0.0, std, size=(len(self.slices), 3))

    def __call__(self, command: np.ndarray) -> np.ndarray:
        noisy = np.array(command, dtype=np.float64)
        for i, where in enumerate(self.slices):
            noisy[where] += self.state[i]
        innovation = self.std * np.sqrt(1.0 - self.decay**2)
        self.state = self.decay * self.state + self.rng.normal(0.0, innovation, size=self.state.shape)
        return noisy


@dataclass
class EpisodeOutcome:
    """One demonstration: its seed, score, number of steps and (when recorded) the staged file."""

    seed: int
    result: TaskResult
    steps: int
    path: Path | None = None


class Demonstrator:
    """An env, a task and a recorder for one process; :meth:`run` performs one seeded demonstration.

    Without ``stage_dir`` nothing is recorded and no camera is rendered (a success count runs ~2x faster;
    rendering changes no physics, so the outcome is the same)."""

    def __init__(self, config: CollectConfig, stage_dir: Path | None = None) -> None:
        from human2locoman.sim.env import EnvConfig, H2LEnv
        from human2locoman.tasks.registry import make_task
        from human2locoman.teleop.recorder import EpisodeRecorder

        self.config = config
        self.task = make_task(config.task, config.body, config.mode, config.object_set, config.task_config)
        make = EnvConfig.full if config.full_resolution else EnvConfig.quick
        self.env = H2LEnv(make(config.body, config.mode, fps=config.fps, objects=self.task.objects()))  # type: ignore[arg-type]
        self.recorder = None
        if stage_dir is not None:
            self.recorder = EpisodeRecorder(
                stage_dir, self.env.embodiment, config.fps, config.task, "scripted", compress=config.compress
            )

    def run(self, seed: int) -> EpisodeOutcome:
        from human2locoman.tasks.operators import make_operator
        from human2locoman.teleop.mapping import HumanMapper, RobotMapper
        from human2locoman.teleop.xr import UnifiedFrame

        env, task, recorder = self.env, self.task, self.recorder
        noise = None
        if self.config.action_noise > 0.0:
            noise = CommandNoise(self.config.action_noise, env.active_arms, self.config.fps, seed)
        plan = task.sample_episode(seed)
        robot = EnvRobot(env, plan.object_poses)
        observation = robot.reset(seed)
        operator = make_operator(task, plan, env)
        mapper: Any = HumanMapper() if self.config.body == "human" else RobotMapper(self.config.mode)  # type: ignore[arg-type]
        first = operator.frame(0.0)
        unified = UnifiedFrame.from_head(first.head)
        mapper.reset(robot.default_command(), unified.apply(first))
        monitor = task.monitor()
        if recorder is not None:
            recorder.begin(seed)
        steps = int(np.ceil(operator.duration_s * self.config.fps))
        for k in range(steps):
            frame = unified.apply(operator.frame(k / self.config.fps))
            observed, command = observation, mapper(frame)
            observation = robot.step(command if noise is None else noise(command), images=recorder is not None)
            if recorder is not None:
                recorder.add(observed, robot.accepted_command() if noise is None else command, frame)
            monitor.update(*task.conditions(env, plan))
        result = monitor.result()
        path = None
        if recorder is not None:
            recorder.metadata.update({"success": int(result.success), "task_score": result.score})
            if result.success or self.config.keep_failures:
                path = recorder.save()
            else:
                recorder.discard()
        return EpisodeOutcome(seed=seed, result=result, steps=steps, path=path)

    def close(self) -> None:
        self.env.close()


def dataset_presets() -> dict[str, dict[str, Any]]:
    """The paper's data table as ``{name: {task, mode, embodiment, episodes}}`` (``configs/tasks/datasets.yaml``)."""
    import yaml

    text = resources.files("human2locoman.configs").joinpath("tasks", DATASETS_FILE).read_text()
    presets: dict[str, dict[str, Any]] = yaml.safe_load(text)
    return presets


def tried_seeds(out: Path) -> dict[int, dict[str, Any]]:
    """Seeds already tried in ``out``, each with its log entry, after any crash: the collect log's entries, and
    for each scripted episode in ``out`` or ``out/failed`` whose seed the log misses (a crash between moving it
    into place and logging it) an entry read from its attributes, appended to the log. A torn last line (a
    crash while it was written) is dropped from the log with a warning."""
    log = out / LOG_FILE
    entries = _read_log(log)
    missing = {seed: entry for seed, entry in _episodes_on_disk(out).items() if seed not in entries}
    if missing:
        LOG.warning("%s: %d episode(s) on disk missing from the log (seeds %s): added", log, len(missing),
                    ", ".join(map(str, sorted(missing))))  # fmt: skip
        with log.open("a") as file:
            for entry in missing.values():
                _append(file, entry)
        entries.update(missing)
    return entries


def _read_log(log: Path) -> dict[int, dict[str, Any]]:
    """The entries of ``log`` by seed. Its last line, when it does not parse, is a torn write: cut off the file,
    with a warning; one that parses but lacks its newline gets it (so that appends start on a line of their own)."""
    if not log.exists():
        return {}
    data = log.read_bytes()
    lines = data.splitlines(keepends=True)
    entries: dict[int, dict[str, Any]] = {}
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            entry = json.loads(line)
            entries[int(entry["seed"])] = entry
        except (ValueError, KeyError, TypeError):
            if number < len(lines):
                raise ConfigError(f"{log}:{number}: not a collect log entry") from None
            LOG.warning("%s:%d: ignoring a torn last line of %d bytes (a crash while it was written)", log, number,
                        len(line))  # fmt: skip
            os.truncate(log, len(data) - len(line))
            atomic.fsync_path(log)
            return entries
    if lines and not lines[-1].endswith(b"\n"):
        with log.open("a") as file:
            file.write("\n")
    return entries


def _episodes_on_disk(out: Path) -> dict[int, dict[str, Any]]:
    """Log entries of the readable scripted episodes in ``out`` and ``out/failed``, from their attributes."""
    found: dict[int, dict[str, Any]] = {}
    for folder in (out, out / FAILED_DIR):
        for path in list_episodes(folder) if folder.is_dir() else []:
            try:
                with open_hdf5(path) as f:
                    attrs, steps = dict(f.attrs), int(f[schema.PROPRIO_KEYS["body"]].shape[0])
            except (DataError, KeyError):
                continue  # not an episode this collection can vouch for (an unreadable one is moved aside later)
            if attr_text(attrs.get("operator", "")) != "scripted" or "seed" not in attrs:
                continue
            found[int(attrs["seed"])] = {
                "seed": int(attrs["seed"]),
                "success": bool(attrs.get("success", False)),
                "task_score": float(attrs.get("task_score", 0.0)),
                "explanation": "recovered from the episode file (its log line was lost)",
                "steps": steps,
                "file": str(path.relative_to(out)),
            }
    return found


def _append(log: Any, entry: dict[str, Any]) -> None:
    """Append one entry to the open log, on disk before this returns."""
    log.write(json.dumps(entry) + "\n")
    log.flush()
    os.fsync(log.fileno())


def collect(config: CollectConfig) -> list[dict[str, Any]]:
    """Generate ``config.episodes`` successful demonstrations in ``config.out`` (counting those already there);
    returns the log entries of this run."""
    out = config.out
    out.mkdir(parents=True, exist_ok=True)
    done = tried_seeds(out)
    have = sum(1 for entry in done.values() if entry.get("success"))
    wanted = config.episodes - have
    entries: list[dict[str, Any]] = []
    if wanted <= 0:
        LOG.info("%s already holds %d successful demonstrations", out, have)
        return entries
    limit = config.seed + config.tries_per_episode * config.episodes
    seeds = [s for s in range(config.seed, limit) if s not in done]
    progress = _progress(wanted, config.progress)
    stage = _fresh_stage(out)
    try:
        with (out / LOG_FILE).open("a") as log:
            entries, wanted = _collect_into(config, stage, seeds, log, progress, wanted)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    progress.close()
    if wanted > 0:
        LOG.warning("only %d of %d demonstrations succeeded", config.episodes - wanted, config.episodes)
    return entries


def _collect_into(
    config: CollectConfig, stage: Path, seeds: list[int], log: Any, progress: Any, wanted: int
) -> tuple[list[dict[str, Any]], int]:
    """Run ``seeds`` until ``wanted`` succeed; each outcome's episode is moved into place, then logged.
    Returns this run's entries and how many successes are still wanted."""
    out = config.out
    entries: list[dict[str, Any]] = []
    outcomes = _outcomes(config, stage, seeds)
    try:
        for outcome in outcomes:
            entry: dict[str, Any] = {
                "seed": outcome.seed,
                "success": outcome.result.success,
                "task_score": outcome.result.score,
                "explanation": outcome.result.explanation,
                "steps": outcome.steps,
            }
            if outcome.path is not None:
                target_dir = out if outcome.result.success else out / FAILED_DIR
                target_dir.mkdir(exist_ok=True)
                target = next_episode_path(target_dir)
                atomic.replace(outcome.path, target)  # on disk before its log line: the episode is authoritative
                entry["file"] = str(target.relative_to(out))
            if not outcome.result.success:
                LOG.info("seed %d failed: %s", outcome.seed, outcome.result.explanation)
            _append(log, entry)
            entries.append(entry)
            if outcome.result.success:
                progress.update(1)
                wanted -= 1
                if wanted == 0:
                    break
    finally:
        outcomes.close()
    return entries, wanted


def _fresh_stage(out: Path) -> Path:
    """An empty ``out/STAGE_DIR``; staging folders a killed run left behind are removed first, with a warning.
    Only one collect writes into ``out`` at a time (the CLI holds its lock)."""
    stale = sorted(p for p in out.glob(".stage*") if p.is_dir())
    if stale:
        LOG.warning("%s: removing staging folder(s) left by an interrupted run: %s", out,
                    ", ".join(p.name for p in stale))  # fmt: skip
    for folder in stale:
        shutil.rmtree(folder)
    stage = out / STAGE_DIR
    stage.mkdir()
    return stage


def _progress(total: int, enabled: bool) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc="demonstrations", unit="ep", disable=not enabled)


def _outcomes(config: CollectConfig, stage: Path, seeds: list[int]) -> Generator[EpisodeOutcome, None, None]:
    """Outcomes in seed order, from one process or a pool (each worker stages files in its own folder)."""
    if config.workers == 1:
        demonstrator = Demonstrator(config, stage / "0")
        try:
            yield from (demonstrator.run(seed) for seed in seeds)
        finally:
            demonstrator.close()
        return
    context = mp.get_context("spawn")
    with context.Pool(config.workers, initializer=_init_worker, initargs=(config, stage, os.getpid())) as pool:
        yield from pool.imap(_run_worker, seeds)


def die_with_parent(parent: int) -> None:
    """Have this process killed when its parent ``parent`` dies (on Linux, by ``PR_SET_PDEATHSIG``); exit at
    once if it already has. A worker's initializer: a killed ``collect`` leaves no worker running."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:  # (an initializer must not raise)
            LOG.warning("worker %d: prctl(PR_SET_PDEATHSIG) failed (%s)", os.getpid(), os.strerror(ctypes.get_errno()))
    if os.getppid() != parent:
        os._exit(1)


_WORKER: Demonstrator | None = None


def _init_worker(config: CollectConfig, stage: Path, parent: int) -> None:
    global _WORKER
    die_with_parent(parent)
    os.environ.setdefault("MUJOCO_GL", "egl")
    _WORKER = Demonstrator(config, stage / str(os.getpid()))


def _run_worker(seed: int) -> EpisodeOutcome:
    assert _WORKER is not None
    return _WORKER.run(seed)
