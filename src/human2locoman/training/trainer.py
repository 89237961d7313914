"""The trainer: one loop for scratch, pretraining, finetuning (``init``) and co-training, 1 or N processes.

Batch order is a pure function of ``(seed, step)``: step ``s`` takes batch ``s % n`` of sampler epoch
``s // n`` (``n`` batches per epoch, each of one embodiment), or with ``cotrain`` a batch of every
embodiment drawn from ``(seed, s)``; every rank takes its slice of that global batch. With the
model, optimizer and RNG states restored from ``checkpoints/last``, a resumed run repeats the loss
curve of an uninterrupted one.
"""

from __future__ import annotations

import json
import logging
import math
import random
import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn
from torch.utils.data import DataLoader, Sampler

from human2locoman.data.dataset import EpisodeDataset, SampleKey
from human2locoman.data.episode import EpisodeFile, list_episodes
from human2locoman.data.loader import Loaders, build_loaders
from human2locoman.data.sampler import EmbodimentBatchSampler
from human2locoman.embodiments import Registry, default_registry
from human2locoman.errors import ConfigError, DataError, UserError
from human2locoman.policy.base import Policy
from human2locoman.policy.pretrained import load_weights
from human2locoman.policy.registry import build_policy
from human2locoman.training import checkpoint as ckpt
from human2locoman.training import distributed as dist_utils
from human2locoman.training.config import TrainConfig, config_changes, train_config
from human2locoman.training.ema import EmaWeights
from human2locoman.training.logging import RunLogger
from human2locoman.training.optim import adamw
from human2locoman.training.precision import Precision, resolve_device, resolve_precision

log = logging.getLogger(__name__)

CHECKPOINT_DIR = "checkpoints"
LAST = "last"
BEST = "best"
RESUMABLE_KEYS = (
    "steps", "eval_every", "eval_batches", "checkpoint_every", "keep_checkpoints", "log_every", "num_workers",
    "description", "init", "data.cache", "data.cache_dir", "replan_every",
)  # fmt: skip
"""Config keys a resumed run may change: ``steps`` (train longer) and those that do not enter the training
computation (validation, logging and checkpoint intervals, data loading, how the policy is executed; ``init``
is read by a fresh run only).
Any other change breaks the exact resume and is refused unless the trainer is told to ``accept_changes``."""

Batch = dict[str, dict[str, Tensor]]


def _parameter_groups(policy: nn.Module, hold_trunk_steps: int) -> tuple[list[dict[str, Any]], list[int]]:
    """The optimizer's parameter groups and, per group, the step before which it is held (learning rate 0): one
    group, or with ``hold_trunk_steps`` the trunk's parameters in a second group held that long."""
    trainable = [(name, p) for name, p in policy.named_parameters() if p.requires_grad]
    if not hold_trunk_steps:
        return [{"params": [p for _, p in trainable]}], [0]
    trunk = [p for name, p in trainable if name.startswith(ckpt.TRUNK_PREFIX)]
    rest = [p for name, p in trainable if not name.startswith(ckpt.TRUNK_PREFIX)]
    return [{"params": rest}, {"params": trunk}], [0, hold_trunk_steps]


def step_checkpoint(step: int) -> str:
    """The name of the checkpoint kept at ``step`` (``keep_checkpoints``): ``step_000500``."""
    return f"step_{step:06d}"


def kept_checkpoints(run_dir: Path) -> dict[int, Path]:
    """Step -> directory of every checkpoint a run kept (``keep_checkpoints``), in step order."""
    found = {}
    for path in sorted((run_dir / CHECKPOINT_DIR).glob("step_*")):
        digits = path.name.removeprefix("step_")
        if digits.isdigit() and path.name == step_checkpoint(int(digits)) and (path / ckpt.META_FILE).is_file():
            found[int(digits)] = path
    return found


class TrainingDivergedError(UserError):
    """The loss became NaN or Inf; the last good checkpoint is kept."""

    exit_code = 3


@dataclass
class TrainResult:
    """What a run did: training losses of steps start_step+1.., validation losses by step, the best one."""

    start_step: int
    steps: int
    losses: list[float] = field(default_factory=list)
    val_losses: dict[int, float] = field(default_factory=dict)
    best_val_loss: float | None = None
    run_dir: Path | None = None


class StepBatches(Sampler[list[SampleKey]]):
    """Infinite global batches from ``start_step`` on, each cut to this rank's slice.

    ``sampler`` is an epoch-seeded batch sampler (``set_epoch`` + ``__len__`` batches per epoch).
    """

    def __init__(self, sampler: EmbodimentBatchSampler, start_step: int, context: dist_utils.DistContext) -> None:
        self.sampler = sampler
        self.start_step = start_step
        self.context = context

    def __iter__(self) -> Iterator[list[SampleKey]]:
        per_epoch = len(self.sampler)
        epoch, skip = divmod(self.start_step, per_epoch)
        while True:
            self.sampler.set_epoch(epoch)
            for position, batch in enumerate(self.sampler):
                if position >= skip:
                    yield dist_utils.rank_slice(batch, self.context)
            epoch, skip = epoch + 1, 0


class CoTrainBatches(Sampler[list[SampleKey]]):
    """Infinite co-training batches: every step holds ``batch_size / E`` samples of each of the E
    embodiments, drawn uniformly from ``(seed, step)``; each rank takes its slice of every sub-batch,
    so all ranks see the same mix and DDP's gradient average equals the one-process gradient."""

    def __init__(
        self, dataset: EpisodeDataset, batch_size: int, seed: int, start_step: int, context: dist_utils.DistContext
    ) -> None:
        names = np.array([r.embodiment for r in dataset.records])[dataset.sample_episodes()]
        self.groups = [np.flatnonzero(names == name) for name in dataset.embodiments]
        if batch_size % (len(self.groups) * context.world_size):
            raise ConfigError(
                f"cotrain: batch_size {batch_size} must be divisible by {len(self.groups)} embodiments x "
                f"{context.world_size} processes"
            )
        self.share = batch_size // len(self.groups)
        self.seed, self.start_step, self.context = seed, start_step, context

    def __iter__(self) -> Iterator[list[SampleKey]]:
        step = self.start_step
        while True:
            rng = np.random.default_rng([self.seed, step])
            batch: list[SampleKey] = []
            for group in self.groups:
                picks = group[rng.integers(0, len(group), self.share)]
                batch += dist_utils.rank_slice([SampleKey(int(i), step) for i in picks], self.context)
            yield batch
            step += 1


def select_embodiments(selectors: Sequence[str] | None, dirs: Sequence[Path], registry: Registry) -> list[str] | None:
    """Embodiment names for ``selectors`` (names, or ``human`` / ``locoman`` for all of that body).

    A body selector is resolved against the embodiments that occur in ``dirs``. None keeps all.
    """
    if selectors is None:
        return None
    names: list[str] = []
    present: list[str] | None = None
    for selector in selectors:
        if selector in registry:
            names.append(registry[selector].name)
            continue
        if selector not in ("human", "locoman"):
            valid = ", ".join(["human", "locoman", *registry.names()])
            raise ConfigError(f"embodiments: unknown selector '{selector}' (valid: {valid})")
        if present is None:
            present = _embodiments_in(dirs, registry)
        names += [name for name in present if registry[name].body == selector]
    names = sorted(set(names))
    if not names:
        where = ", ".join(str(d) for d in dirs)
        raise DataError(where, f"no episodes of the selected embodiments ({', '.join(selectors)})")
    return names


def _embodiments_in(dirs: Sequence[Path], registry: Registry) -> list[str]:
    found: set[str] = set()
    for directory in dirs:
        if not directory.is_dir():
            raise DataError(directory, "no such directory")
        for path in list_episodes(directory):
            with EpisodeFile(path, registry=registry) as episode:
                found.add(episode.embodiment)
    return sorted(found)


def _to_device(batch: Mapping[str, Mapping[str, Tensor]], device: torch.device) -> Batch:
    return {emb: {k: v.to(device, non_blocking=True) for k, v in sample.items()} for emb, sample in batch.items()}


def _seed_everything(seed: int) -> None:
    torch.manual_seed(seed)
    np.random.seed(seed % 2**32)
    random.seed(seed)


class Trainer:
    """Builds data, policy and optimizer from a ``TrainConfig`` and runs the loop.

    ``run_dir`` receives ``checkpoints/last``, ``checkpoints/best`` (lowest validation loss), with
    ``keep_checkpoints`` also ``checkpoints/step_<n>`` at every checkpoint step (weights only), and
    ``tensorboard/``. ``resume`` continues from ``checkpoints/last`` (model, optimizer, step, RNG states) with
    the same config but for :data:`RESUMABLE_KEYS`, or any config with ``accept_changes``.
    """

    def __init__(
        self,
        config: TrainConfig,
        data_dirs: Sequence[str | Path],
        run_dir: str | Path,
        *,
        resume: bool = False,
        accept_changes: bool = False,
        progress: bool = True,
        registry: Registry | None = None,
    ) -> None:
        self.config = config
        self.data_dirs = [Path(d) for d in data_dirs]
        self.run_dir = Path(run_dir)
        self.resume = resume
        self.accept_changes = accept_changes
        self.progress = progress
        self.registry = registry or default_registry()
        self.context = dist_utils.env_context()
        self.device = resolve_device(config.device, self.context.local_rank)
        self.precision: Precision = resolve_precision(config.precision, self.device)
        self.ema: EmaWeights | None = None

    # ------------------------------------------------------------------------------------------ setup

    @property
    def checkpoint_dir(self) -> Path:
        return self.run_dir / CHECKPOINT_DIR

    def _build_loaders(self) -> Loaders:
        c = self.config
        if c.batch_size % self.context.world_size:
            raise ConfigError(f"batch_size {c.batch_size} must be divisible by {self.context.world_size} processes")
        embodiments = select_embodiments(c.embodiments, self.data_dirs, self.registry)
        return build_loaders(
            self.data_dirs,
            self.config.data,
            c.batch_size,
            c.num_workers,
            c.seed,
            embodiments,
            registry=self.registry,
            progress=self.progress and self.context.is_main,
        )

    def _build_policy(self, loaders: Loaders) -> Policy:
        _seed_everything(self.config.seed)  # identical initial weights on every rank
        return build_policy(
            self.config.model.name,
            self.config.model.config,
            embodiments=[self.registry[name] for name in loaders.embodiments],
            image_sizes=self.config.data.image_sizes,
            chunk_size=self.config.data.chunk_size,
        )

    def _train_iterator(self, loaders: Loaders, start_step: int) -> Iterator[Batch]:
        sampler = loaders.train.batch_sampler
        if not isinstance(sampler, EmbodimentBatchSampler):
            raise TypeError(f"expected an EmbodimentBatchSampler, got {type(sampler).__name__}")
        c = self.config
        batches: Sampler[list[SampleKey]] = (
            CoTrainBatches(loaders.train_dataset, c.batch_size, c.seed, start_step, self.context)
            if c.cotrain
            else StepBatches(sampler, start_step, self.context)
        )
        loader = DataLoader(
            loaders.train_dataset,
            batch_sampler=batches,
            collate_fn=loaders.train.collate_fn,
            num_workers=self.config.num_workers,
            worker_init_fn=loaders.train.worker_init_fn,
            multiprocessing_context=loaders.train.multiprocessing_context,
            generator=torch.Generator().manual_seed(self.config.seed + start_step),
        )
        return iter(loader)

    def _validation_batches(self, loaders: Loaders) -> list[int]:
        """Indices of the fixed validation subset that this rank evaluates."""
        if loaders.val is None:
            return []
        count = min(self.config.eval_batches, len(loaders.val))
        return list(range(self.context.rank, count, self.context.world_size))

    def _meta(
        self, policy: Policy, loaders: Loaders, step: int, best: float | None, val: float | None
    ) -> ckpt.CheckpointMeta:
        return ckpt.CheckpointMeta(
            model_name=self.config.model.name,
            model_config=policy.config.to_dict(),
            train_config=self.config.to_dict(),
            embodiments=ckpt.embodiment_specs([self.registry[n] for n in loaders.embodiments]),
            statistics=loaders.statistics.to_dict(),
            image_sizes={view: list(size) for view, size in self.config.data.image_sizes.items()},
            chunk_size=self.config.data.chunk_size,
            step=step,
            seed=self.config.seed,
            best_val_loss=best,
            val_loss=val,
            data_dirs=self._recorded_data(),
        )

    # ------------------------------------------------------------------------------------------ loop

    def fit(self) -> TrainResult:
        """Train to ``config.steps``; raises TrainingDivergedError on a non-finite loss."""
        dist_utils.init_process_group(self.context, self.device)
        try:
            return self._fit()
        finally:
            dist_utils.shutdown()

    def _fit(self) -> TrainResult:
        c, context, device = self.config, self.context, self.device
        resumed = self._resume_meta() if self.resume else None
        loaders = self._build_loaders()
        policy = self._build_policy(loaders)
        if c.init.checkpoint is not None and not self.resume:
            copied = ckpt.initialize_from(policy, c.init.checkpoint, c.init.mode)
            log.info("initialised %d tensors from %s (%s)", len(copied), c.init.checkpoint, c.init.mode)
        policy.to(device)
        groups, held_until = _parameter_groups(policy, c.init.freeze_trunk_steps if c.init.checkpoint else 0)
        optimizer = adamw(groups, c.optimizer.lr, c.optimizer.weight_decay, device)
        self.ema = EmaWeights(policy, c.ema_decay) if c.ema_decay is not None else None
        start_step, best, rng_states = 0, None, None
        if resumed is not None:
            start_step, best, rng_states = self._restore(resumed, policy, optimizer)
        model = dist_utils.wrap_model(policy, context, device)
        result = TrainResult(start_step=start_step, steps=c.steps, best_val_loss=best, run_dir=self.run_dir)
        if start_step >= c.steps:
            log.info("nothing to do: the run is already at step %d of %d", start_step, c.steps)
            return result
        _seed_everything(c.seed + context.rank)
        batches = self._train_iterator(loaders, start_step)
        if rng_states is not None:
            if len(rng_states) == context.world_size:
                ckpt.set_rng_state(rng_states[context.rank])
            else:
                log.warning(
                    "resume: RNG states saved for %d processes, not %d; reseeded", len(rng_states), context.world_size
                )
        validation = self._validation_batches(loaders)
        window_start, window_steps = time.perf_counter(), 0
        with RunLogger(self.run_dir, start_step, c.steps, enabled=context.is_main, progress=self.progress) as run_log:
            run_log.message(
                f"training {c.model.name} on {', '.join(loaders.embodiments)}: steps {start_step}..{c.steps}, "
                f"batch {c.batch_size}, {self.precision.name} on {device}, {context.world_size} process(es)"
            )
            for step in range(start_step, c.steps):
                lr = c.optimizer.lr_at(step, c.steps)
                for group, until in zip(optimizer.param_groups, held_until, strict=True):
                    group["lr"] = 0.0 if step < until else lr
                loss, info = self._train_step(model, optimizer, _to_device(next(batches), device))
                if not math.isfinite(loss):
                    self._diverged(step, run_log)
                if self.ema is not None:
                    self.ema.update(policy, step)
                done, window_steps = step + 1, window_steps + 1
                result.losses.append(loss)
                val_loss = None
                if loaders.val is not None and (done % c.eval_every == 0 or done == c.steps):
                    with self._averaged(policy):
                        val_loss = result.val_losses[done] = self._validate(policy, loaders, validation)
                    run_log.scalars(done, {"val/loss": val_loss})
                    if result.best_val_loss is None or val_loss < result.best_val_loss:
                        result.best_val_loss = val_loss
                        self._save(BEST, policy, None, loaders, done, val_loss, val_loss)
                if done % c.log_every == 0 or done == c.steps:
                    rate = window_steps * c.batch_size / max(time.perf_counter() - window_start, 1e-9)
                    run_log.scalars(done, {**info, "lr": lr, "samples_per_s": rate}, "train/")
                    window_start, window_steps = time.perf_counter(), 0
                if done % c.checkpoint_every == 0 or done == c.steps:
                    self._save(LAST, policy, optimizer, loaders, done, result.best_val_loss, val_loss)
                    if c.keep_checkpoints:
                        self._save(step_checkpoint(done), policy, None, loaders, done, result.best_val_loss, val_loss)
                run_log.advance(loss, val_loss)
        return result

    def _train_step(
        self, model: nn.Module, optimizer: torch.optim.Optimizer, batch: Batch
    ) -> tuple[float, dict[str, float]]:
        """One optimizer step; returns the loss averaged over ranks (NaN, without a step, if any rank's is)."""
        optimizer.zero_grad(set_to_none=True)
        with self.precision.autocast():
            loss, info = model(batch)
        if dist_utils.any_rank(not bool(torch.isfinite(loss.detach())), self.context, self.device):
            return math.nan, info
        loss.backward()
        if self.config.optimizer.grad_clip is not None:
            torch.nn.utils.clip_grad_norm_(model.parameters(), self.config.optimizer.grad_clip)
        optimizer.step()
        total = dist_utils.sum_across_ranks([float(loss.detach())], self.context, self.device)[0]
        return total / self.context.world_size, info

    @torch.no_grad()
    def _validate(self, policy: Policy, loaders: Loaders, indices: Sequence[int]) -> float:
        """Mean loss over the fixed validation subset (its batches spread over the ranks)."""
        assert loaders.val is not None
        policy.eval()
        total, count = 0.0, 0
        wanted, last = set(indices), max(indices, default=-1)
        for index, batch in enumerate(loaders.val):
            if index > last:
                break
            if index in wanted:
                with self.precision.autocast():
                    loss, _ = policy(_to_device(batch, self.device))
                total, count = total + float(loss), count + 1
        policy.train()
        sums = dist_utils.sum_across_ranks([total, float(count)], self.context, self.device)
        return sums[0] / max(sums[1], 1.0)

    def _save(
        self,
        name: str,
        policy: Policy,
        optimizer: torch.optim.Optimizer | None,
        loaders: Loaders,
        step: int,
        best: float | None,
        val: float | None,
    ) -> None:
        states = dist_utils.gather_objects(ckpt.rng_state(), self.context)
        if not self.context.is_main:
            return
        meta = self._meta(policy, loaders, step, best, val)
        meta.rng_states = states
        training = ckpt.state_tensors(policy) if self.ema is not None and optimizer is not None else None
        with self._averaged(policy):
            ckpt.save_checkpoint(self.checkpoint_dir / name, policy, meta, optimizer, training)

    def _averaged(self, policy: Policy) -> AbstractContextManager[None]:
        """``policy`` holds the weights a run validates and saves inside the block: the average with
        ``ema_decay``, else its own."""
        return self.ema.applied(policy) if self.ema is not None else nullcontext()

    def _recorded_data(self) -> list[str]:
        """The data folders as a checkpoint records them (``CheckpointMeta.data_dirs``): absolute."""
        return [str(d.resolve()) for d in self.data_dirs]

    def _resume_meta(self) -> ckpt.CheckpointMeta:
        """``checkpoints/last``'s metadata, refused when its model or (unless ``accept_changes``) its config
        differs from this run's beyond :data:`RESUMABLE_KEYS`."""
        last = self.checkpoint_dir / LAST
        try:
            meta = ckpt.read_meta(last)
        except DataError as exc:
            raise ConfigError(f"--resume: {exc}") from None
        if meta.model_name != self.config.model.name:
            raise ConfigError(
                f"--resume: {last} holds a '{meta.model_name}' model, the config asks '{self.config.model.name}'"
            )
        before = json.loads(json.dumps(train_config(meta.train_config).to_dict()))
        now = json.loads(json.dumps(self.config.to_dict()))  # tuples as lists, as in the checkpoint
        changes = [
            f"{key} {old} -> {new}"
            for key, old, new in config_changes(before, now)
            if not any(key == k or key.startswith(f"{k}.") for k in RESUMABLE_KEYS)
        ]
        data = self._recorded_data()
        if meta.data_dirs and meta.data_dirs != data:
            changes.append(f"--data {' '.join(meta.data_dirs)} -> {' '.join(data)}")
        if changes and not self.accept_changes:
            raise ConfigError(
                f"--resume: {last} was trained with other settings ({', '.join(changes)}); an exact resume needs "
                "the same: drop the change, use another --out, or --overwrite to resume with it"
            )
        return meta

    def _restore(
        self, meta: ckpt.CheckpointMeta, policy: Policy, optimizer: torch.optim.Optimizer
    ) -> tuple[int, float | None, list[dict[str, Any]]]:
        last = self.checkpoint_dir / LAST
        saved = ckpt.read_tensors(last)
        own = ckpt.TRAINING_FILE if (ckpt.resolve_checkpoint_dir(last) / ckpt.TRAINING_FILE).is_file() else None
        load_weights(policy, ckpt.read_tensors(last, own) if own else saved, str(last))
        if self.ema is not None:
            self.ema.load_state_dict(saved)
        ckpt.load_optimizer_state(optimizer, policy, ckpt.read_tensors(last, ckpt.OPTIMIZER_FILE), str(last))
        log.info("resuming from %s at step %d", last, meta.step)
        return meta.step, meta.best_val_loss, meta.rng_states

    def _diverged(self, step: int, run_log: RunLogger) -> None:
        last = self.checkpoint_dir / LAST
        kept = (
            f"last good checkpoint: {last} (step {ckpt.read_meta(last).step})"
            if (last / ckpt.META_FILE).is_file()
            else "no checkpoint was written yet"
        )
        run_log.close()
        raise TrainingDivergedError(f"training loss became NaN/Inf at step {step + 1}; stopped ({kept})")
