"""Batches of one embodiment each: the training and validation batch samplers, the collate, worker seeding.

A batch is ``{embodiment: {key: (B, ...)}}``. Batch composition is decided in the main process from
``(seed, epoch)`` and each sample's content from ``(seed, epoch, index)``, so batches are identical for
any number of DataLoader workers.
"""

from __future__ import annotations

import random
from collections.abc import Iterator, Sequence

import cv2
import numpy as np
import torch
from torch.utils.data import Sampler, default_collate

from human2locoman.data.dataset import EpisodeDataset, SampleKey
from human2locoman.errors import ConfigError

Batch = dict[str, dict[str, torch.Tensor]]


def _embodiment_indices(dataset: EpisodeDataset) -> dict[str, np.ndarray]:
    """Embodiment -> its sample indices ``(n,)``, ascending; embodiments sorted by name."""
    names = np.array([r.embodiment for r in dataset.records])[dataset.sample_episodes()]
    return {name: np.flatnonzero(names == name) for name in dataset.embodiments}


class EmbodimentBatchSampler(Sampler[list[SampleKey]]):
    """Training batches of ``batch_size`` samples of one embodiment, drawn with replacement.

    A sample of directory ``d`` (with ``n_d`` samples) is drawn with probability proportional to
    ``w_d / n_d``, so directory ``d`` supplies a share ``w_d / sum(w)`` of all samples; without
    ``weights``, ``w_d = n_d`` (uniform over samples). Each batch first draws its embodiment by the total
    probability of its samples, then its samples. Every pass over the sampler is one epoch of
    ``max(1, N // batch_size)`` batches drawn from ``(seed, epoch)``; the epoch counts passes (see
    :meth:`set_epoch` to resume).
    """

    def __init__(
        self, dataset: EpisodeDataset, batch_size: int, *, seed: int = 0, weights: Sequence[float] | None = None
    ) -> None:
        if batch_size < 1:
            raise ConfigError(f"batch_size must be a positive integer, got {batch_size}")
        directories = np.array([r.directory for r in dataset.records])[dataset.sample_episodes()]
        _, directory_ids, counts = np.unique(directories, return_inverse=True, return_counts=True)
        if weights is None:
            probability = np.ones(len(dataset))
        else:
            if max(directories) >= len(weights):
                raise ConfigError(f"dataset_weights has {len(weights)} entries, directory {max(directories)} has none")
            probability = np.asarray(weights, dtype=np.float64)[directories] / counts[directory_ids]
        self.batch_size = batch_size
        self.seed = seed
        self.epoch = 0
        self.num_batches = max(1, len(dataset) // batch_size)
        self._indices = list(_embodiment_indices(dataset).values())
        self._cdfs = [np.cumsum(probability[indices]) for indices in self._indices]
        totals = np.array([cdf[-1] for cdf in self._cdfs])
        self._embodiment_probability = totals / totals.sum()

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __len__(self) -> int:
        return self.num_batches

    def __iter__(self) -> Iterator[list[SampleKey]]:
        epoch = self.epoch
        self.epoch += 1
        rng = np.random.default_rng([self.seed, epoch])
        for _ in range(self.num_batches):
            group = int(rng.choice(len(self._indices), p=self._embodiment_probability))
            cdf = self._cdfs[group]
            picks = np.searchsorted(cdf, rng.random(self.batch_size) * cdf[-1], side="right")
            chosen = self._indices[group][np.minimum(picks, len(cdf) - 1)]
            yield [SampleKey(int(i), epoch) for i in chosen]


class SequentialBatchSampler(Sampler[list[int]]):
    """Validation batches in a fixed order: each embodiment's samples in index order, in chunks of ``batch_size``."""

    def __init__(self, dataset: EpisodeDataset, batch_size: int) -> None:
        if batch_size < 1:
            raise ConfigError(f"batch_size must be a positive integer, got {batch_size}")
        self._batches = [
            indices[start : start + batch_size].tolist()
            for indices in _embodiment_indices(dataset).values()
            for start in range(0, len(indices), batch_size)
        ]

    def __len__(self) -> int:
        return len(self._batches)

    def __iter__(self) -> Iterator[list[int]]:
        return iter(self._batches)


class ValidationBatchSampler(Sampler[list[int]]):
    """Validation batches drawn across every held-out episode and time step: each embodiment's samples in
    an order shuffled by ``seed``, cut into batches of ``batch_size``, the embodiments' batches interleaved.

    The first ``n`` batches are thus a seeded random subset of all validation frames of every embodiment
    (a validation budget of ``n`` batches sees all episodes, not the first frames of one); all batches
    together are every sample once.
    """

    def __init__(self, dataset: EpisodeDataset, batch_size: int, seed: int = 0) -> None:
        if batch_size < 1:
            raise ConfigError(f"batch_size must be a positive integer, got {batch_size}")
        rng = np.random.default_rng([seed, 0x7A1])
        per_embodiment = []
        for indices in _embodiment_indices(dataset).values():
            order = rng.permutation(indices)
            per_embodiment.append([order[i : i + batch_size].tolist() for i in range(0, len(order), batch_size)])
        rounds = max(len(batches) for batches in per_embodiment)
        self._batches = [b[i] for i in range(rounds) for b in per_embodiment if i < len(b)]

    def __len__(self) -> int:
        return len(self._batches)

    def __iter__(self) -> Iterator[list[int]]:
        return iter(self._batches)


class EmbodimentCollate:
    """Samples -> ``{embodiment: {key: (B, ...)}}``, grouping by each sample's episode's embodiment."""

    def __init__(self, dataset: EpisodeDataset) -> None:
        self._embodiments = tuple(r.embodiment for r in dataset.records)

    def __call__(self, samples: Sequence[dict[str, torch.Tensor]]) -> Batch:
        groups: dict[str, list[dict[str, torch.Tensor]]] = {}
        for sample in samples:
            groups.setdefault(self._embodiments[int(sample["episode"])], []).append(sample)
        return {name: default_collate(group) for name, group in groups.items()}


def seed_worker(worker_id: int) -> None:
    """DataLoader ``worker_init_fn``: seed numpy and ``random`` from the worker's torch seed; one cv2 thread."""
    seed = torch.initial_seed() % 2**32
    np.random.seed(seed)
    random.seed(seed)
    cv2.setNumThreads(1)
