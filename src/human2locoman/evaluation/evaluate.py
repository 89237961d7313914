"""Many rollouts of several checkpoints, in- and out-of-distribution, in parallel processes; validation loss.

:func:`evaluate` plans one :class:`RolloutJob` per (checkpoint, split, index) with seeds from
``rollout.rollout_seeds`` (the same episodes for every checkpoint), runs them in one process or in a
``ProcessPoolExecutor`` (forkserver or spawn context; each worker builds one env per object set and one
policy per checkpoint, with one torch thread), and gathers the records in job order, so the result does
not depend on the number of workers. With ``val_data`` each checkpoint's validation loss is the
sample-weighted mean of its training loss over every frame of that directory, normalised with the
checkpoint's own statistics.
"""

from __future__ import annotations

import concurrent.futures
import logging
import multiprocessing as mp
import os
import re
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from human2locoman.errors import ConfigError, DataError, UserError
from human2locoman.evaluation.metrics import SplitMetrics, summarize
from human2locoman.evaluation.rollout import (
    SPLITS,
    RolloutConfig,
    RolloutJob,
    RolloutRecord,
    RolloutSession,
    check_checkpoint,
    rollout_seeds,
)

LOG = logging.getLogger(__name__)
VIDEO_DIR = "videos"


class RolloutError(UserError):
    """A user error raised inside a worker process, naming the rollout."""


@dataclass(frozen=True)
class EvalConfig:
    """An evaluation: ``checkpoints`` (label -> directory) under ``rollout``; ``rollouts`` in-distribution
    and ``ood_rollouts`` out-of-distribution rollouts each; ``videos``: the first N in-distribution rollouts
    of every checkpoint are filmed into ``out/videos``, and where none of them succeeded, its first successful
    in-distribution rollout too (:func:`film_first_success`); ``rerun``: each filmed rollout also as a Rerun
    recording beside its video (``.rrd``)."""

    checkpoints: Mapping[str, Path]
    out: Path
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    rollouts: int = 24
    ood_rollouts: int = 12
    workers: int = 1
    seed: int = 0
    videos: int = 0
    rerun: bool = False
    val_data: Path | None = None
    progress: bool = True

    def __post_init__(self) -> None:
        if not self.checkpoints:
            raise ConfigError("--checkpoint: give at least one checkpoint directory")
        if self.rollouts < 0 or self.ood_rollouts < 0 or self.rollouts + self.ood_rollouts == 0:
            raise ConfigError(f"--rollouts and --ood-rollouts must be >= 0, not both 0; got "
                              f"{self.rollouts}, {self.ood_rollouts}")  # fmt: skip
        if self.workers < 1:
            raise ConfigError(f"--workers must be >= 1, got {self.workers}")
        if self.seed < 0:
            raise ConfigError(f"--seed must be >= 0, got {self.seed}")
        if self.videos < 0:
            raise ConfigError(f"--videos must be >= 0, got {self.videos}")
        if self.val_data is not None and not self.val_data.is_dir():
            raise DataError(self.val_data, "--val-data: no such directory")

    @property
    def split_counts(self) -> dict[str, int]:
        """Rollouts per checkpoint of each split."""
        return {"id": self.rollouts, "ood": self.ood_rollouts}


@dataclass
class CheckpointResult:
    """One checkpoint's evaluation: metrics per split (``id``, ``ood``), its rollouts, validation loss."""

    label: str
    path: Path
    model: str
    step: int
    metrics: dict[str, SplitMetrics]
    records: list[RolloutRecord]
    val_loss: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "path": str(self.path),
            "model": self.model,
            "step": self.step,
            "val_loss": self.val_loss,
            "metrics": {split: m.to_dict() for split, m in self.metrics.items()},
            "rollouts": [r.to_dict() for r in self.records],
        }


@dataclass
class EvalResult:
    """Every checkpoint's result, the task's substeps, the settings and the wall time."""

    task: str
    mode: str
    seed: int
    substeps: tuple[str, ...]
    checkpoints: list[CheckpointResult]
    settings: dict[str, Any]
    seconds: float = 0.0

    @property
    def rollouts_per_minute(self) -> float:
        count = sum(len(c.records) for c in self.checkpoints)
        return 60.0 * count / self.seconds if self.seconds > 0 else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready; everything but ``timing`` and the rollouts' ``seconds`` is a function of the seed."""
        return {
            "task": self.task,
            "mode": self.mode,
            "seed": self.seed,
            "substeps": list(self.substeps),
            "settings": self.settings,
            "checkpoints": [c.to_dict() for c in self.checkpoints],
            "timing": {"seconds": round(self.seconds, 3), "rollouts_per_minute": round(self.rollouts_per_minute, 3)},
        }


def checkpoint_label(path: Path) -> str:
    """A short name for a checkpoint directory: ``<run>/<name>`` for ``<run>/checkpoints/<name>``, else its name."""
    parts = path.resolve().parts
    if len(parts) >= 3 and parts[-2] == "checkpoints":
        return f"{parts[-3]}/{parts[-1]}"
    return path.name or str(path)


def label_checkpoints(specs: Sequence[str]) -> dict[str, Path]:
    """``LABEL=PATH`` or ``PATH`` arguments -> ``{label: path}``; labels must be unique."""
    labelled: dict[str, Path] = {}
    for spec in specs:
        label, sep, path = spec.partition("=")
        directory = Path(path) if sep and label else Path(spec)
        name = label if sep and label else checkpoint_label(directory)
        if name in labelled:
            raise ConfigError(f"--checkpoint: two checkpoints are labelled {name!r}; name them LABEL=PATH")
        labelled[name] = directory
    return labelled


def video_name(label: str, split: str, index: int) -> str:
    return f"{re.sub(r'[^A-Za-z0-9_.-]+', '_', label)}_{split}_{index}.mp4"


def plan_jobs(config: EvalConfig) -> list[RolloutJob]:
    """Every rollout of the evaluation, checkpoint by checkpoint, in-distribution first."""
    jobs = []
    for label, path in config.checkpoints.items():
        for split, count in config.split_counts.items():
            for index, seed in enumerate(rollout_seeds(config.seed, split, count)):
                filmed = split == "id" and index < config.videos
                video = config.out / VIDEO_DIR / video_name(label, split, index) if filmed else None
                rerun = video.with_suffix(".rrd") if video is not None and config.rerun else None
                jobs.append(RolloutJob(label, path, split, index, seed, video, rerun))
    return jobs


def run_rollouts(
    jobs: Sequence[RolloutJob], config: RolloutConfig, workers: int = 1, progress: bool = False
) -> list[RolloutRecord]:
    """The records of ``jobs``, in job order, from this process (``workers == 1``) or a process pool."""
    from tqdm import tqdm

    bar = tqdm(total=len(jobs), desc="rollouts", unit="rollout", disable=not progress)
    records: list[RolloutRecord | None] = [None] * len(jobs)
    try:
        if workers == 1 or len(jobs) <= 1:
            with _torch_threads(1):
                session = RolloutSession(config)
                try:
                    for i, job in enumerate(jobs):
                        records[i] = _rollout(session, job)
                        bar.update(1)
                finally:
                    session.close()
        else:
            context = mp.get_context("forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn")
            with concurrent.futures.ProcessPoolExecutor(
                min(workers, len(jobs)), mp_context=context, initializer=_init_worker, initargs=(config,)
            ) as pool:
                futures = {pool.submit(_run_worker, job): i for i, job in enumerate(jobs)}
                for future in concurrent.futures.as_completed(futures):
                    records[futures[future]] = future.result()
                    bar.update(1)
    finally:
        bar.close()
    return [r for r in records if r is not None]


def film_first_success(
    config: EvalConfig,
    jobs: Sequence[RolloutJob],
    records: Sequence[RolloutRecord],
    run: Callable[[Sequence[RolloutJob], RolloutConfig], list[RolloutRecord]] = run_rollouts,
) -> list[RolloutRecord]:
    """``records`` (of ``jobs``, in job order) where, with videos asked for, each checkpoint none of whose
    filmed rollouts succeeded has its first successful in-distribution rollout run again with a camera
    (``run``, in this process: a seed gives the same rollout in a worker or here), so that a report shows a
    success; that rollout's record is the filmed run's."""
    out = list(records)
    if config.videos == 0:
        return out
    for label in config.checkpoints:
        own = [i for i, r in enumerate(out) if r.label == label and r.split == "id"]
        if any(out[i].success and out[i].video for i in own):
            continue
        first = next((i for i in own if out[i].success), None)
        if first is None:
            continue
        video = config.out / VIDEO_DIR / video_name(label, "id", out[first].index)
        job = replace(jobs[first], video=video, rerun=video.with_suffix(".rrd") if config.rerun else None)
        out[first] = run([job], config.rollout)[0]
    return out


def validation_loss(path: Path, data_dir: Path, mode: str) -> float:
    """Sample-weighted mean training loss of checkpoint ``path`` over every frame of ``data_dir``'s episodes
    of the checkpoint's embodiments, with the checkpoint's statistics, chunk size and image sizes."""
    import torch

    from human2locoman.data.dataset import DataConfig, EpisodeDataset
    from human2locoman.data.frame_cache import DecodedFrames
    from human2locoman.data.loader import load_records
    from human2locoman.data.sampler import EmbodimentCollate, SequentialBatchSampler
    from human2locoman.embodiments import default_registry
    from human2locoman.policy.pretrained import image_sizes_of, load_pretrained, relative_actions_of, statistics_of

    check_checkpoint(path, mode)
    policy, meta = load_pretrained(path)
    registry = default_registry()
    records = [r for r in load_records([data_dir], registry) if r.embodiment in meta.embodiments]
    if not records:
        raise DataError(data_dir, f"--val-data: no episodes of {path}'s embodiments {sorted(meta.embodiments)}")
    sizes = image_sizes_of(meta)
    relative = relative_actions_of(meta)
    data = DataConfig(chunk_size=int(meta.chunk_size), image_sizes=dict(sizes), relative_actions=relative, cache="off")
    frames = {view: DecodedFrames(view, sizes[view], registry) for view in {v for r in records for v in r.views}}
    dataset = EpisodeDataset(records, statistics_of(meta), data, frames)
    batch_size = int(meta.train_config.get("batch_size", 16))
    collate = EmbodimentCollate(dataset)
    total, count = 0.0, 0
    with torch.inference_mode():
        for indices in SequentialBatchSampler(dataset, batch_size):
            loss, _ = policy(collate([dataset[i] for i in indices]))
            total, count = total + float(loss) * len(indices), count + len(indices)
    return total / count


def evaluate(config: EvalConfig) -> EvalResult:
    """Run the whole evaluation (checks every checkpoint first); videos go to ``config.out / videos``."""
    from human2locoman.tasks.registry import make_task

    c = config.rollout
    metas = {label: check_checkpoint(path, c.mode) for label, path in config.checkpoints.items()}
    tasks = [
        make_task(c.task, "locoman", c.mode, SPLITS[s], c.task_config) for s, n in config.split_counts.items() if n
    ]
    substeps = tuple(tasks[0].substeps)  # every object set checked here, before any worker starts
    jobs = plan_jobs(config)
    LOG.info("eval: %d checkpoint(s) x (%d in-distribution + %d out-of-distribution) rollouts of %s %s, %d worker(s)",
             len(metas), config.rollouts, config.ood_rollouts, c.task, c.mode, config.workers)  # fmt: skip
    start = time.perf_counter()
    records = film_first_success(config, jobs, run_rollouts(jobs, c, config.workers, config.progress))
    seconds = time.perf_counter() - start
    results = []
    for label, path in config.checkpoints.items():
        own = [r for r in records if r.label == label]
        metrics = {split: summarize([r for r in own if r.split == split], substeps) for split in SPLITS}
        val = validation_loss(path, config.val_data, c.mode) if config.val_data is not None else None
        meta = metas[label]
        results.append(CheckpointResult(label, path, meta.model_name, int(meta.step), metrics, own, val))
    settings = {
        "rollouts": config.rollouts,
        "ood_rollouts": config.ood_rollouts,
        "fps": c.fps,
        "max_steps": c.max_steps,
        "replan_every": c.replan_every,
        "ensemble_decay": c.ensemble_decay,
        "stop_on_success": c.stop_on_success,
        "stop_on_loss": c.stop_on_loss,
        "task_config": None if c.task_config is None else str(c.task_config),
        "val_data": None if config.val_data is None else str(config.val_data),
        "object_sets": dict(SPLITS),
    }
    return EvalResult(c.task, c.mode, config.seed, substeps, results, settings, seconds)


def _rollout(session: RolloutSession, job: RolloutJob) -> RolloutRecord:
    from human2locoman.evaluation.recording import write_rollout_rrd, write_rollout_video

    start = time.perf_counter()
    outcome = session.run(job, record_frames=job.video is not None)
    record = RolloutRecord.from_result(job, outcome.result, time.perf_counter() - start)
    if job.video is not None:
        write_rollout_video(job.video, outcome.frames, record, session.config.fps)
    if job.rerun is not None:
        write_rollout_rrd(job.rerun, outcome, record, session.config.fps)
    return record


@contextmanager
def _torch_threads(count: int) -> Iterator[None]:
    """Run with ``count`` torch threads (as the pool's workers do, so serial and parallel results agree)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(count)
    try:
        yield
    finally:
        torch.set_num_threads(before)


_SESSION: RolloutSession | None = None


def _init_worker(config: RolloutConfig) -> None:
    global _SESSION
    os.environ.setdefault("MUJOCO_GL", "egl")
    import torch

    torch.set_num_threads(1)
    _SESSION = RolloutSession(config)


def _run_worker(job: RolloutJob) -> RolloutRecord:
    assert _SESSION is not None, "the pool initializer builds the session"
    try:
        return _rollout(_SESSION, job)
    except UserError as exc:  # re-raised as a plain UserError: subclasses with other signatures do not unpickle
        raise RolloutError(f"rollout {job.label} {job.split} #{job.index} (seed {job.seed}): {exc}") from None
