"""The training dataset: one sample per frame, its observation and the action chunk that starts there.

``DataConfig`` holds the options of the whole data pipeline. ``read_record`` loads an episode's vector
streams once, in the learning representation (``data/representation.py``), together with its masks;
``EpisodeDataset`` turns records into samples of the contract in ``docs/architecture.md``:

* ``obs.<view>`` ``(3, H, W)`` ImageNet-normalised, only for the views the episode has;
* ``obs.<m>`` ``(D,)`` and ``action.<m>`` ``(h, D)`` normalised, masked dims zeroed; the chunk is
  ``a[t : t + h]``, padded past the end by repeating the last action, with ``is_pad`` ``(h,)`` True there;
  a modality of ``DataConfig.relative_actions`` is ``a[t : t + h] - o[t]``, relative to the observation
  at the chunk's start;
* ``mask.obs.<m>``, ``mask.action.<m>`` ``(D,)`` bool; ``episode`` (index into ``records``), ``frame`` int64.

Augmentation randomness derives from ``(seed, epoch, index)`` only, through :class:`SampleKey`, so a
sample does not depend on its batch, its worker or the number of workers.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Protocol

import numpy as np
import torch
from torch.utils.data import Dataset

from human2locoman.config import check, is_number
from human2locoman.data import representation, schema
from human2locoman.data.episode import EpisodeFile
from human2locoman.data.statistics import DEFAULT_STD_FLOOR, Statistics
from human2locoman.data.transforms import Augmentation, normalize_image
from human2locoman.embodiments import Registry
from human2locoman.errors import ConfigError, DataError

DEFAULT_IMAGE_SIZES = {"main": (120, 320), "wrist": (120, 160)}
"""The quick training resolution, ``view: (H, W)``."""
IDLE_TOLERANCE = 3e-3
"""How far an action may move within an idle chunk (``drop_idle``; learning representation: 3 mm, 3e-3 of rot6d
and of a gripper angle): the scripted operator's hand still drifts by about 1 mm steps through the dead-band while
it waits."""
IDLE_OBSERVED = "obs.gripper", 0.02
"""The observation that must stay still too for a chunk to be idle (the DART noise moves the others) and its
tolerance: 0.02 rad, about 1 % of the jaw's range (a jaw closed on a toy still creeps while it squeezes)."""


@dataclass(frozen=True)
class DataConfig:
    """Options of the data pipeline.

    ``image_sizes``: training resolution per view, ``(H, W)``. ``val_fraction``: share of each
    directory's episodes (per embodiment) held out, chosen with ``split_seed``. ``color_jitter`` /
    ``random_crop`` / ``random_shift``: training augmentation (see ``transforms.Augmentation``).
    ``relative_actions``: action modalities learned relative to the observation
    (``representation.RELATIVE_TO``: ``action.eef - obs.eef``, ``action.body - obs.body`` in the learning
    representation), so that every chunk starts from where the robot is; the policy runner adds the
    observation back. ``cache``: ``"auto"``
    builds and uses decoded frame caches in ``cache_dir`` (default ``<dataset dir>/.h2l_cache``),
    ``"off"`` decodes every sample. ``skip_bad``: skip unreadable episodes with a warning.
    ``dataset_weights``: one weight per directory, the share of samples drawn from it (default:
    proportional to its frames). ``std_floor``: lower bound of every normalisation std.
    ``drop_idle``: no sample starts where the demonstration waits unobservably (:func:`idle_starts`: the whole
    action chunk stays at its first action and the observed gripper stays still): a policy shown only waiting in
    a state it cannot tell apart from the other moments of that wait would wait there forever; the frames
    still feed other samples' chunks.
    ``future_images``: each sample also carries ``future.<view>``, the view's frame at the chunk's last
    step ``min(t + chunk_size - 1, T - 1)`` with the same augmentation (HIT's future-feature target).
    """

    chunk_size: int = 60
    image_sizes: dict[str, tuple[int, int]] = field(default_factory=lambda: dict(DEFAULT_IMAGE_SIZES))
    val_fraction: float = 0.1
    split_seed: int = 0
    color_jitter: float = 0.0
    random_crop: float | None = None
    random_shift: int = 0
    relative_actions: tuple[str, ...] = ()
    cache: Literal["auto", "off"] = "auto"
    cache_dir: Path | None = None
    skip_bad: bool = False
    dataset_weights: tuple[float, ...] | None = None
    std_floor: float = DEFAULT_STD_FLOOR
    drop_idle: bool = False
    future_images: bool = False

    def __post_init__(self) -> None:
        check(
            isinstance(self.chunk_size, int) and self.chunk_size >= 1,
            f"data.chunk_size must be a positive integer, got {self.chunk_size!r}",
        )
        sizes: dict[str, tuple[int, int]] = {}
        for view, size in dict(self.image_sizes).items():
            check(
                len(size) == 2 and all(isinstance(v, int) and v > 0 for v in size),
                f"data.image_sizes.{view} must be (height, width) positive integers, got {size!r}",
            )
            sizes[view] = (int(size[0]), int(size[1]))
        check(
            is_number(self.val_fraction) and 0.0 <= self.val_fraction < 1.0,
            f"data.val_fraction must be in [0, 1), got {self.val_fraction!r}",
        )
        check(self.cache in ("auto", "off"), f"data.cache must be 'auto' or 'off', got {self.cache!r}")
        weights = self.dataset_weights
        if weights is not None:
            weights = tuple(float(w) for w in weights)
            check(
                all(np.isfinite(w) and w > 0 for w in weights),
                f"data.dataset_weights must be positive numbers, got {list(weights)}",
            )
        check(
            is_number(self.std_floor) and self.std_floor > 0.0,
            f"data.std_floor must be positive, got {self.std_floor!r}",
        )
        normalised = {
            "image_sizes": sizes,
            "cache_dir": None if self.cache_dir is None else Path(self.cache_dir),
            "dataset_weights": weights,
            "relative_actions": representation.check_relative(self.relative_actions),
        }
        for name, value in normalised.items():
            object.__setattr__(self, name, value)  # frozen: the values as given, in their canonical types
        Augmentation(self.color_jitter, self.random_crop, self.random_shift)

    @property
    def augmentation(self) -> Augmentation:
        return Augmentation(self.color_jitter, self.random_crop, self.random_shift)


@dataclass(frozen=True)
class EpisodeRecord:
    """An episode's vectors in memory, learning representation, not normalised.

    ``vectors``: ``obs.<m>`` ``(T, D)`` and ``action.<m>`` ``(T, D)`` float32; ``masks``: the same keys,
    ``(D,)`` bool; ``views``: the camera views it has; ``directory``: index of its dataset directory.
    """

    path: Path
    directory: int
    embodiment: str
    length: int
    views: tuple[str, ...]
    signature: str
    vectors: Mapping[str, np.ndarray]
    masks: Mapping[str, np.ndarray]


def read_record(path: Path, directory: int, registry: Registry) -> EpisodeRecord:
    """Read an episode's vectors and masks; an unreadable or malformed file raises ``DataError``."""
    with EpisodeFile(path, registry=registry) as episode:
        proprio, actions, _, file_masks = episode.vectors()
        embodiment = registry[episode.embodiment]
        views = tuple(
            view
            for view in episode.image_views
            if embodiment.has_image(view) and bool(np.any(file_masks.get(f"img_{view}", True)))
        )
        length, signature = episode.length, episode.source_signature()
    vectors: dict[str, np.ndarray] = {}
    masks: dict[str, np.ndarray] = {}
    streams = (
        ("obs", schema.PROPRIO_GROUP, "proprio", proprio, embodiment.modalities.proprio, embodiment.proprio_masks),
        ("action", schema.ACTION_GROUP, "act", actions, embodiment.modalities.actions, embodiment.action_masks),
    )
    for kind, group, mask_prefix, arrays, layouts, default_masks in streams:
        for layout in layouts:
            file_key, mask_key = f"{group}/{layout.name}", f"{mask_prefix}_{layout.name}"
            raw = arrays.get(layout.name)
            if raw is None:
                raise DataError(path, "missing stream", key=file_key)
            if raw.shape != (length, layout.dim):
                raise DataError(path, f"expected shape ({length}, {layout.dim}), got {raw.shape}", key=file_key)
            if not np.isfinite(raw).all():
                raise DataError(path, "contains NaN or Inf", key=file_key)
            raw_mask = file_masks.get(mask_key, default_masks[layout.name])
            if np.shape(raw_mask) != (layout.dim,):
                raise DataError(path, f"expected shape ({layout.dim},)", key=f"{schema.MASK_GROUP}/{mask_key}")
            vectors[f"{kind}.{layout.name}"] = representation.encode(layout, raw)
            masks[f"{kind}.{layout.name}"] = representation.encode_mask(layout, raw_mask)
    return EpisodeRecord(path, directory, embodiment.name, length, views, signature, vectors, masks)


def chunk_rows(length: int, chunk_size: int) -> np.ndarray:
    """``(T, h)`` int: the frames of every chunk of a ``length``-frame episode, ``min(t + k, T - 1)``."""
    return np.minimum(np.arange(length)[:, None] + np.arange(chunk_size)[None, :], length - 1)


def relative_chunks(record: EpisodeRecord, modality: str, chunk_size: int) -> np.ndarray:
    """``(T * h, D)``: every chunk of action ``modality`` relative to the observation at its start,
    ``a[min(t + k, T - 1)] - o[t]`` for all ``t < T``, ``k < h`` (what a relative modality is normalised on)."""
    actions = record.vectors[f"action.{modality}"]
    observed = record.vectors[f"obs.{representation.RELATIVE_TO[modality]}"]
    rows = chunk_rows(record.length, chunk_size)
    return representation.to_relative(actions[rows], observed[:, None, :]).reshape(-1, actions.shape[-1])


def idle_starts(record: EpisodeRecord, chunk_size: int) -> np.ndarray:
    """``(T,)`` bool: frames whose chunk of every action modality stays at its first action and whose observed
    gripper stays where it is over the chunk (``IDLE_TOLERANCE``, ``IDLE_OBSERVED``): a wait the observation cannot tell
    apart from its other moments. A wait for the gripper to open or close is not idle: the gripper shows it."""
    rows = chunk_rows(record.length, chunk_size)
    idle = np.ones(record.length, dtype=bool)
    for key, values in record.vectors.items():
        tolerance = IDLE_OBSERVED[1] if key == IDLE_OBSERVED[0] else IDLE_TOLERANCE
        if key.startswith("action.") or key == IDLE_OBSERVED[0]:
            moved = np.abs(values[rows] - values[:, None, :]).max(axis=(1, 2))
            idle &= moved <= tolerance
    return idle


def statistics_vectors(record: EpisodeRecord, config: DataConfig) -> dict[str, np.ndarray]:
    """The values the normalisation statistics are fitted on: the record's vectors, with each relative action
    modality's chunks (:func:`relative_chunks`) instead of its absolute values."""
    vectors = dict(record.vectors)
    for name in config.relative_actions:
        vectors[f"action.{name}"] = relative_chunks(record, name, config.chunk_size)
    return vectors


class FrameSource(Protocol):
    """Frames of one view at the training resolution."""

    def frame(self, episode: Path, t: int) -> np.ndarray:
        """``(H, W, 3)`` uint8 RGB of frame ``t`` of ``episode``."""
        ...


@dataclass(frozen=True)
class SampleKey:
    """What a batch sampler yields per sample: the index and the epoch (which seeds augmentation)."""

    index: int
    epoch: int


class EpisodeDataset(Dataset[dict[str, torch.Tensor]]):
    """Samples over all frames of ``records``; ``augment`` enables ``config``'s augmentation (training).

    Vectors are normalised once at construction; images come from ``frames[view]``.
    """

    def __init__(
        self,
        records: Sequence[EpisodeRecord],
        statistics: Statistics,
        config: DataConfig,
        frames: Mapping[str, FrameSource],
        *,
        augment: bool = False,
        seed: int = 0,
    ) -> None:
        if not records:
            raise ConfigError("a dataset needs at least one episode")
        self.records = tuple(records)
        self.chunk_size = config.chunk_size
        self.future_images = config.future_images
        self.augmentation = config.augmentation if augment and config.augmentation.enabled else None
        self.seed = seed
        self._frames = dict(frames)
        lengths = np.array([r.length for r in self.records], dtype=np.int64)
        self._ends = np.cumsum(lengths)
        self._starts = self._ends - lengths
        starts = [np.flatnonzero(~idle_starts(r, config.chunk_size)) if config.drop_idle else np.arange(r.length)
                  for r in self.records]  # fmt: skip
        self._rows = np.concatenate([s + first for s, first in zip(starts, self._starts, strict=True)])
        self.keys = tuple(self.records[0].vectors)
        self.statistics = statistics
        self.relative = {f"action.{m}": f"obs.{representation.RELATIVE_TO[m]}" for m in config.relative_actions}
        self._vectors = {key: self._normalized(key, statistics) for key in self.keys if key not in self.relative}
        self._absolute = {key: self._raw(key) for key in {*self.relative, *self.relative.values()}}
        # numpy, not torch: a DataLoader worker receives the dataset pickled, and every torch tensor in it
        # travels as one shared-memory file descriptor (hundreds of episodes exceed the forkserver's limit)
        self._masks = [{key: np.array(r.masks[key], dtype=bool) for key in self.keys} for r in self.records]

    def _normalized(self, key: str, statistics: Statistics) -> np.ndarray:
        """``(N_frames, D)`` float32 over all records: normalised with their embodiment's stats, masked dims 0."""
        parts = [statistics.normalize(r.embodiment, key, r.vectors[key]) * r.masks[key] for r in self.records]
        return np.ascontiguousarray(np.concatenate(parts, axis=0), dtype=np.float32)

    def _raw(self, key: str) -> np.ndarray:
        """``(N_frames, D)`` float32 over all records, not normalised (a relative chunk is formed per sample)."""
        return np.ascontiguousarray(np.concatenate([r.vectors[key] for r in self.records], axis=0), dtype=np.float32)

    def __len__(self) -> int:
        return len(self._rows)

    @property
    def embodiments(self) -> list[str]:
        """The embodiments present, sorted."""
        return sorted({r.embodiment for r in self.records})

    def sample_episodes(self) -> np.ndarray:
        """``(N,)`` int64: the record index of every sample."""
        return np.searchsorted(self._ends, self._rows, side="right").astype(np.int64)

    def locate(self, index: int) -> tuple[int, int]:
        """Sample index -> ``(record index, frame t)``."""
        if not 0 <= index < len(self):
            raise IndexError(f"sample index {index} out of range 0..{len(self) - 1}")
        row = int(self._rows[index])
        episode = int(np.searchsorted(self._ends, row, side="right"))
        return episode, row - int(self._starts[episode])

    def __getitem__(self, item: int | SampleKey) -> dict[str, torch.Tensor]:
        index, epoch = (item.index, item.epoch) if isinstance(item, SampleKey) else (int(item), 0)
        episode, t = self.locate(index)
        record = self.records[episode]
        sample: dict[str, torch.Tensor] = {}
        start, length = int(self._starts[episode]), record.length
        frames = {"obs": t, "future": min(t + self.chunk_size - 1, length - 1)} if self.future_images else {"obs": t}
        for prefix, frame in frames.items():
            rng = np.random.default_rng([self.seed, epoch, index]) if self.augmentation else None
            for view in record.views:
                image = self._frames[view].frame(record.path, frame)
                if rng is not None and self.augmentation is not None:
                    image = self.augmentation(image, rng)
                sample[f"{prefix}.{view}"] = torch.from_numpy(normalize_image(image))
        steps = np.arange(t, t + self.chunk_size)
        rows = start + np.minimum(steps, length - 1)
        for key in self.keys:
            if key in self.relative:
                chunk = representation.to_relative(
                    self._absolute[key][rows], self._absolute[self.relative[key]][start + t]
                )
                normalized = self.statistics.normalize(record.embodiment, key, chunk) * self._masks[episode][key]
                sample[key] = torch.from_numpy(normalized.astype(np.float32))
                continue
            values = self._vectors[key]
            sample[key] = torch.from_numpy(values[start + t].copy() if key.startswith("obs.") else values[rows])
        sample["is_pad"] = torch.from_numpy(steps >= length)
        for key, mask in self._masks[episode].items():
            sample[f"mask.{key}"] = torch.from_numpy(mask.copy())
        sample["episode"] = torch.tensor(episode, dtype=torch.int64)
        sample["frame"] = torch.tensor(t, dtype=torch.int64)
        return sample
