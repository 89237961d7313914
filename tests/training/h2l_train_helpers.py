"""Helpers for the trainer tests: a tiny registered policy and small synthetic datasets.

``tiny_test`` is a real, trainable Policy (per-embodiment tokenizers, a shared trunk, per-modality
detokenizers) small enough that dozens of optimizer steps take a second on 2 cores, so the trainer's
mechanics (overfitting, resume, DDP, NaN) are tested without a ResNet.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import torch
from torch import Tensor, nn

from human2locoman.data.synthetic import write_dataset
from human2locoman.embodiments import Embodiment
from human2locoman.policy.base import Policy, PolicyConfig
from human2locoman.policy.registry import register_policy
from human2locoman.training.config import TrainConfig, train_config

TINY = "tiny_test"


@dataclass
class TinyConfig(PolicyConfig):
    hidden_dim: int = 32
    trunk_dropout: float = 0.0


@register_policy(TINY)
class TinyPolicy(Policy):
    """Proprio + mean image colour -> MLP tokenizer -> MLP trunk -> one linear head per action modality."""

    config_class = TinyConfig
    config: TinyConfig

    def __init__(
        self,
        config: TinyConfig,
        *,
        embodiments: Sequence[Embodiment],
        image_sizes: Mapping[str, tuple[int, int]],
        chunk_size: int,
    ) -> None:
        super().__init__(config, embodiments=embodiments, image_sizes=image_sizes, chunk_size=chunk_size)
        proprio = sum(self.learning_dims("proprio").values())
        actions = self.learning_dims("actions")
        width = config.hidden_dim
        self.tokenizers = nn.ModuleDict(
            {e.name: nn.ModuleDict({"proprio": nn.Linear(proprio + 3 * len(e.images), width)}) for e in embodiments}
        )
        self.trunk = nn.Sequential(nn.GELU(), nn.Dropout(config.trunk_dropout), nn.Linear(width, width), nn.GELU())
        self.detokenizers = nn.ModuleDict(
            {
                e.name: nn.ModuleDict({m: nn.Linear(width, chunk_size * actions[m]) for m in self.used_actions(e.name)})
                for e in embodiments
            }
        )

    def compute(self, embodiment: str, obs: Mapping[str, Tensor]) -> tuple[dict[str, Tensor], dict[str, Tensor]]:
        e = self.embodiments[embodiment]
        parts = [self.proprio(embodiment, obs, layout.name) for layout in self.modalities.proprio]
        parts += [obs[f"obs.{view}"].mean(dim=(2, 3)) for view in e.images]
        hidden = self.trunk(self.tokenizers_of(embodiment)["proprio"](torch.cat(parts, dim=-1)))
        dims = self.learning_dims("actions")
        heads = self.detokenizers_of(embodiment)
        out = {m: heads[m](hidden).view(hidden.shape[0], self.chunk_size, dims[m]) for m in heads}
        return out, {}


def tiny_config(**overrides: object) -> TrainConfig:
    """A fast config for the tiny policy (fp32, CPU, no workers); keyword overrides by field name."""
    raw: dict[str, object] = {
        "model": {"name": TINY, "config": {"hidden_dim": 32}},
        "data": {"chunk_size": 4, "image_sizes": {"main": [16, 32], "wrist": [16, 16]}, "val_fraction": 0.3},
        "optimizer": {"lr": 3e-3, "weight_decay": 1e-4},
        "trunk_dropout": 0.0,
        "batch_size": 4,
        "steps": 8,
        "eval_every": 4,
        "eval_batches": 2,
        "checkpoint_every": 4,
        "log_every": 2,
        "precision": "fp32",
        "device": "cpu",
        "num_workers": 0,
    }
    raw.update(overrides)
    return train_config(raw)


def make_dataset(root: Path, embodiment: str, episodes: int = 3, length: int = 10, seed: int = 0) -> Path:
    """Write synthetic episodes of ``embodiment`` (16x32 images) into ``root / embodiment``."""
    directory = root / embodiment
    write_dataset(directory, embodiment, episodes, length, image_size=(16, 32), seed=seed)
    return directory


def ddp_worker(rank: int, world_size: int, port: int, raw_config: dict, data_dirs: list[str], run_dir: str) -> None:
    """``torch.multiprocessing.spawn`` target: one rank of a CPU (gloo) DDP run of the trainer."""
    import os

    from human2locoman.training.trainer import Trainer

    os.environ.update(
        {
            "RANK": str(rank),
            "LOCAL_RANK": str(rank),
            "WORLD_SIZE": str(world_size),
            "MASTER_ADDR": "127.0.0.1",
            "MASTER_PORT": str(port),
        }
    )
    torch.set_num_threads(1)
    Trainer(train_config(raw_config), data_dirs, run_dir, progress=False).fit()
