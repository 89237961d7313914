"""``build_loaders``: the one call the trainer makes to get its data.

Directories -> episode records (vectors in memory) -> frame caches -> an episode-level split per
directory and embodiment -> statistics fitted on the training split -> datasets -> DataLoaders whose
batches are ``{embodiment: {key: (B, ...)}}`` (see ``docs/architecture.md``).
"""

from __future__ import annotations

import hashlib
import logging
import multiprocessing
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from multiprocessing.context import BaseContext
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader, Sampler

from human2locoman.data.dataset import (
    DataConfig,
    EpisodeDataset,
    EpisodeRecord,
    FrameSource,
    read_record,
    statistics_vectors,
)
from human2locoman.data.episode import list_episodes
from human2locoman.data.frame_cache import CachedFrames, CacheSource, DecodedFrames, open_frame_cache
from human2locoman.data.sampler import EmbodimentBatchSampler, EmbodimentCollate, ValidationBatchSampler, seed_worker
from human2locoman.data.statistics import Statistics
from human2locoman.embodiments import Registry, default_registry
from human2locoman.errors import ConfigError, DataError

__all__ = ["DataConfig", "Loaders", "build_loaders", "load_records", "split_episodes", "worker_context"]

log = logging.getLogger(__name__)


@dataclass
class Loaders:
    """What the trainer gets: loaders, the training statistics and the embodiments present."""

    train: DataLoader
    val: DataLoader | None
    statistics: Statistics
    embodiments: list[str]
    train_dataset: EpisodeDataset
    val_dataset: EpisodeDataset | None


def build_loaders(
    dirs: Sequence[Path],
    data: DataConfig,
    batch_size: int,
    num_workers: int,
    seed: int,
    embodiments: Sequence[str] | None = None,
    *,
    statistics: Statistics | None = None,
    registry: Registry | None = None,
    progress: bool = True,
) -> Loaders:
    """Training and validation loaders over the episodes of ``dirs`` (each directory one dataset); a
    ``batch_size`` larger than the training samples is refused before any batch is drawn.

    ``embodiments`` restricts which embodiments are loaded. ``statistics`` (e.g. a checkpoint's, to
    resume) replaces fitting them on the training split. The validation loader (None when
    ``data.val_fraction`` leaves no episode out) runs without augmentation in a fixed order that spreads every
    prefix of batches over all held-out episodes and time steps (``ValidationBatchSampler``). Batches
    and augmentation derive from ``seed`` only, so ranks with the same seed draw the same global batches
    (slice them per rank); the frame cache is built once under a file lock when ranks start together.
    """
    registry = registry or default_registry()
    if batch_size < 1 or num_workers < 0:
        raise ConfigError(f"batch_size must be >= 1 and num_workers >= 0, got {batch_size}, {num_workers}")
    dirs = [Path(d) for d in dirs]
    if data.dataset_weights is not None and len(data.dataset_weights) != len(dirs):
        raise ConfigError(f"data.dataset_weights has {len(data.dataset_weights)} entries for {len(dirs)} directories")
    records = load_records(dirs, registry, skip_bad=data.skip_bad)
    wanted = None if embodiments is None else [registry[name].name for name in embodiments]
    views = sorted({view for r in records if wanted is None or r.embodiment in wanted for view in r.views})
    frames, bad = _frame_sources(dirs, records, views, data, registry, progress)
    records = _select([r for r in records if r.path not in bad], dirs, wanted)
    train, val = split_episodes(records, dirs, data.val_fraction, data.split_seed)
    if statistics is None:
        fitted = ((r.embodiment, statistics_vectors(r, data), r.masks) for r in train)
        statistics = Statistics.fit(fitted, std_floor=data.std_floor)
    train_dataset = EpisodeDataset(train, statistics, data, frames, augment=True, seed=seed)
    if batch_size > len(train_dataset):
        where = ", ".join(str(d) for d in dirs)
        raise ConfigError(f"batch_size {batch_size} is larger than the {len(train_dataset)} training samples "
                          f"of {where}; lower --batch-size")  # fmt: skip
    train_sampler = EmbodimentBatchSampler(train_dataset, batch_size, seed=seed, weights=data.dataset_weights)
    train_loader = _data_loader(train_dataset, train_sampler, num_workers, seed)
    val_dataset = val_loader = None
    if val:
        val_dataset = EpisodeDataset(val, statistics, data, frames, augment=False, seed=seed)
        val_sampler = ValidationBatchSampler(val_dataset, batch_size, data.split_seed)
        val_loader = _data_loader(val_dataset, val_sampler, num_workers, seed)
    return Loaders(train_loader, val_loader, statistics, train_dataset.embodiments, train_dataset, val_dataset)


def worker_context() -> BaseContext:
    """Where DataLoader workers start: a forkserver, a clean process that forks them.

    Forking the training process itself copies whatever locks its other threads hold at that moment
    (loggers, image libraries, event writers) and can hang a worker; the forkserver has no such state,
    and with this module preloaded there a worker starts without importing torch again.
    """
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload([__name__])
    return context


def _data_loader(dataset: EpisodeDataset, batch_sampler: Sampler, num_workers: int, seed: int) -> DataLoader:
    """Workers seeded by ``seed`` and persistent (the samplers carry the epoch, so they need no refresh)."""
    return DataLoader(
        dataset,
        batch_sampler=batch_sampler,
        collate_fn=EmbodimentCollate(dataset),
        num_workers=num_workers,
        worker_init_fn=seed_worker,
        generator=torch.Generator().manual_seed(seed),
        persistent_workers=num_workers > 0,
        multiprocessing_context=worker_context() if num_workers > 0 else None,
    )


def load_records(dirs: Sequence[Path], registry: Registry, *, skip_bad: bool = False) -> list[EpisodeRecord]:
    """Every episode of ``dirs``, vectors read; bad files raise ``DataError`` or, with ``skip_bad``, are skipped."""
    if not dirs:
        raise ConfigError("no dataset directories given")
    records = []
    for index, directory in enumerate(dirs):
        if not directory.is_dir():
            raise DataError(directory, "not a directory" if directory.exists() else "no such directory")
        paths = list_episodes(directory)
        if not paths:
            raise DataError(directory, "no episode files (episode_<n>.hdf5)")
        for path in paths:
            try:
                record = read_record(path, index, registry)
            except DataError as exc:
                if not skip_bad:
                    raise
                log.warning("skipping bad episode: %s", exc)
                continue
            records.append(record)
    return records


def split_episodes(
    records: Sequence[EpisodeRecord], dirs: Sequence[Path], val_fraction: float, seed: int
) -> tuple[list[EpisodeRecord], list[EpisodeRecord]]:
    """Episode-level split, separately per (directory, embodiment); returns ``(train, val)`` in input order.

    A group of ``n >= 2`` episodes gives ``round(val_fraction * n)`` (at least 1, at most ``n - 1``) to
    validation, chosen by a generator seeded with ``seed`` and the directory's name and embodiment, so
    a group's split does not depend on the other directories. A single-episode group stays in training.
    """
    groups: dict[tuple[int, str], list[int]] = {}
    for position, record in enumerate(records):
        groups.setdefault((record.directory, record.embodiment), []).append(position)
    held_out: set[int] = set()
    for (directory, embodiment), members in groups.items():
        n = len(members)
        if val_fraction <= 0.0 or n < 2:
            continue
        n_val = min(max(1, round(val_fraction * n)), n - 1)
        key = zlib.crc32(f"{Path(dirs[directory]).name}/{embodiment}".encode())
        order = np.random.default_rng([seed, key]).permutation(n)
        held_out.update(members[i] for i in order[:n_val])
    train = [r for i, r in enumerate(records) if i not in held_out]
    val = [r for i, r in enumerate(records) if i in held_out]
    return train, val


def _select(
    records: Sequence[EpisodeRecord], dirs: Sequence[Path], wanted: Sequence[str] | None
) -> list[EpisodeRecord]:
    """The records of the ``wanted`` embodiments (all when None); each wanted one must have episodes."""
    where = ", ".join(str(d) for d in dirs)
    present = {r.embodiment for r in records}
    for name in wanted or ():
        if name not in present:
            raise ConfigError(f"no episodes of embodiment '{name}' in {where}")
    selected = [r for r in records if wanted is None or r.embodiment in wanted]
    if not selected:
        raise DataError(where, "no usable episodes")
    return selected


def _cache_dir(directory: Path, data: DataConfig) -> Path:
    if data.cache_dir is None:
        return directory / ".h2l_cache"
    digest = hashlib.sha1(str(directory.resolve()).encode()).hexdigest()[:8]
    return data.cache_dir / f"{directory.name}-{digest}"


def _frame_sources(
    dirs: Sequence[Path],
    records: Sequence[EpisodeRecord],
    views: Sequence[str],
    data: DataConfig,
    registry: Registry,
    progress: bool,
) -> tuple[dict[str, FrameSource], set[Path]]:
    """A frame source per view (cached unless ``data.cache`` is off) and the episodes found bad.

    A cache holds every episode of its directory that has the view, whichever embodiments this run
    uses, so runs on different subsets share it. With ``skip_bad``, episodes whose frames cannot be
    decoded are returned as bad; a cache directory that cannot be written falls back to decoding per
    sample, with a warning.
    """
    sources: dict[str, FrameSource] = {}
    bad: set[Path] = set()
    for view in views:
        if view not in data.image_sizes:
            raise ConfigError(f"no training size for image view '{view}' (set data.image_sizes.{view})")
        size = data.image_sizes[view]
        if data.cache == "off":
            sources[view] = DecodedFrames(view, size, registry)
            continue
        by_directory: dict[int, list[CacheSource]] = {}
        for r in records:
            if view in r.views:
                by_directory.setdefault(r.directory, []).append(CacheSource(r.path, r.signature, r.length))
        try:
            caches = [
                open_frame_cache(
                    _cache_dir(dirs[i], data),
                    view,
                    size,
                    cached,
                    registry=registry,
                    skip_bad=data.skip_bad,
                    progress=progress,
                )
                for i, cached in by_directory.items()
            ]
        except OSError as exc:
            log.warning("cannot write the frame cache (%s); decoding frames per sample", exc)
            sources[view] = DecodedFrames(view, size, registry)
            continue
        for cache in caches:
            for path, reason in cache.failed.items():
                log.warning("skipping bad episode: %s", reason)
                bad.add(path)
        sources[view] = CachedFrames(caches)
    return sources, bad
