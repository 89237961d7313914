"""The typed training configuration, its strict loading from plain dicts and ``--set`` overrides.

A ``TrainConfig`` is built from a mapping (a preset after ``extends`` is resolved) by :func:`train_config`
(``human2locoman.config.from_dict``: unknown keys are named with the valid ones). Its ``data`` is the data
pipeline's ``DataConfig`` and its ``model.config`` the policy's own config class, both validated then.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import typing
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import yaml

from human2locoman.config import check_choice, check_int, check_keys, check_number, from_dict, to_dict
from human2locoman.data.dataset import DataConfig
from human2locoman.errors import ConfigError
from human2locoman.policy.base import PolicyConfig
from human2locoman.policy.registry import make_config, policy_classes

Precision = Literal["auto", "fp32", "bf16"]
Schedule = Literal["constant", "cosine"]
Device = Literal["auto", "cpu", "cuda"]
InitMode = Literal["trunk", "trunk+tokenizer_attention"]
INJECTED_MODEL_KEYS = ("trunk_dropout", "dropout", "channels_last")
"""Policy config keys set from the training config's own ``trunk_dropout`` (``dropout`` where a policy has no
``trunk_dropout``, as HIT: its stack is its trunk) and ``channels_last``."""


@dataclass(frozen=True)
class ModelConfig:
    """Which policy to build (a name of ``policy.registry``) and its config, of that policy's config class.

    Built from a mapping by :meth:`from_dict`, which validates ``config`` with the policy's own class. The keys the
    training config owns (:data:`INJECTED_MODEL_KEYS`) are set by :class:`TrainConfig` and left out of
    :meth:`to_dict`.
    """

    name: str = "mxt"
    config: PolicyConfig = field(default_factory=lambda: make_config("mxt"))

    def __post_init__(self) -> None:
        make_config(self.name, self.config)  # ConfigError: an unknown policy or a config of another one

    @classmethod
    def from_dict(cls, raw: object, where: str = "model") -> ModelConfig:
        raw = check_keys(cls, raw, where)
        name = raw.get("name", cls.name)
        if not isinstance(name, str) or not name:
            raise ConfigError(f"{where}.name must be a policy name, got {name!r}")
        values = raw.get("config", {})
        for key in INJECTED_MODEL_KEYS:
            if isinstance(values, Mapping) and key in values:
                top = "channels_last" if key == "channels_last" else "trunk_dropout"
                raise ConfigError(f"{where}.config.{key}: set the top-level '{top}' instead")
        config_class, _ = policy_classes(name)
        return cls(name, from_dict(config_class, values, f"{where}.config"))

    def to_dict(self) -> dict[str, Any]:
        values = {k: v for k, v in self.config.to_dict().items() if k not in INJECTED_MODEL_KEYS}
        return {"name": self.name, "config": values}


@dataclass(frozen=True)
class OptimizerConfig:
    """AdamW; ``grad_clip`` is a max global gradient norm (None = off).

    The learning rate rises linearly over ``warmup_steps`` from ``lr / warmup_steps`` to ``lr``, then stays
    (``schedule: constant``, the paper's) or follows a half cosine down to 0 at the run's last step
    (``cosine``); :meth:`lr_at` is the rate of each step, a pure function of the step (exact resume).
    """

    lr: float = 5e-5
    weight_decay: float = 1e-4
    grad_clip: float | None = None
    schedule: Schedule = "constant"
    warmup_steps: int = 0

    def lr_at(self, step: int, total_steps: int) -> float:
        """The learning rate of step ``step`` (0-based) of a ``total_steps`` run."""
        if step < self.warmup_steps:
            return self.lr * (step + 1) / self.warmup_steps
        if self.schedule == "constant":
            return self.lr
        decay_steps = max(total_steps - self.warmup_steps, 1)
        progress = min((step - self.warmup_steps) / decay_steps, 1.0)
        return self.lr * 0.5 * (1.0 + math.cos(math.pi * progress))

    def __post_init__(self) -> None:
        check_choice("optimizer.schedule", self.schedule, typing.get_args(Schedule))
        check_int("optimizer.warmup_steps", self.warmup_steps, allow_zero=True)
        check_number("optimizer.lr", self.lr, 0.0)
        if self.lr <= 0:
            raise ConfigError(f"optimizer.lr must be positive, got {self.lr!r}")
        check_number("optimizer.weight_decay", self.weight_decay, 0.0)
        if self.grad_clip is not None:
            check_number("optimizer.grad_clip", self.grad_clip, 0.0)
            if self.grad_clip <= 0:
                raise ConfigError(f"optimizer.grad_clip must be positive or null, got {self.grad_clip!r}")


@dataclass(frozen=True)
class InitConfig:
    """Weights a finetuning run starts from.

    ``checkpoint`` is a checkpoint directory (or None: random init); ``mode`` ``trunk`` copies only the
    trunk, ``trunk+tokenizer_attention`` also the tokenizers' cross-attention of shared modalities.
    ``freeze_trunk_steps``: for that many first steps the copied trunk is held (learning rate 0) while the
    new tokenizers and detokenizers learn to use it, then everything trains (linear probing, then
    finetuning: Kumar et al. 2022, "Fine-Tuning can Distort Pretrained Features").
    """

    checkpoint: str | None = None
    mode: InitMode = "trunk"
    freeze_trunk_steps: int = 0

    def __post_init__(self) -> None:
        if self.checkpoint is not None and not isinstance(self.checkpoint, str):
            raise ConfigError(f"init.checkpoint must be a path or null, got {self.checkpoint!r}")
        check_choice("init.mode", self.mode, typing.get_args(InitMode))
        check_int("init.freeze_trunk_steps", self.freeze_trunk_steps, allow_zero=True)


@dataclass(frozen=True)
class TrainConfig:
    """Everything a training run needs, besides the data directories.

    ``embodiments`` restricts training to the listed selectors, each an embodiment name or a body
    (``human`` | ``locoman``: all its embodiments); None trains on every embodiment in the data.
    ``cotrain`` puts every embodiment in every step's batch (``batch_size`` split evenly) instead of
    one embodiment per batch drawn by the data's sampler.
    ``trunk_dropout`` and ``channels_last`` are written into the policy config (``trunk_dropout``, or
    ``dropout`` for a policy without one, e.g. HIT). ``precision`` ``auto`` = bf16 autocast where the
    hardware has native bf16, else fp32. ``keep_checkpoints`` keeps a checkpoint of every ``checkpoint_every``
    step beside ``last`` (for learning curves and choosing by closed-loop success). Intervals are in steps;
    ``eval_batches`` fixes the validation subset (the first N validation batches, drawn across every held-out
    episode and time step). ``replan_every``: how many steps of each predicted chunk the trained policy executes
    before it predicts the next (None: the whole chunk, as the paper); stored with the checkpoint, it is what
    ``h2l eval``, ``h2l deploy`` and experiments use unless told otherwise (``checkpoint.replan_every_of``).
    ``ema_decay``: validate and save an exponential moving average of the weights with this decay
    (``training.ema``; None: the weights of the last step); ``checkpoints/last`` also keeps the last step's own
    weights for ``--resume``.
    """

    model: ModelConfig = field(default_factory=ModelConfig)
    data: DataConfig = field(default_factory=DataConfig)
    optimizer: OptimizerConfig = field(default_factory=OptimizerConfig)
    init: InitConfig = field(default_factory=InitConfig)
    embodiments: list[str] | None = None
    cotrain: bool = False
    trunk_dropout: float = 0.1
    batch_size: int = 16
    steps: int = 1000
    seed: int = 0
    eval_every: int = 1000
    eval_batches: int = 8
    checkpoint_every: int = 1000
    keep_checkpoints: bool = False
    log_every: int = 20
    precision: Precision = "fp32"
    channels_last: bool = False
    device: Device = "auto"
    num_workers: int = 0
    replan_every: int | None = None
    ema_decay: float | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if self.embodiments is not None and (
            not isinstance(self.embodiments, list | tuple)
            or not self.embodiments
            or not all(isinstance(e, str) for e in self.embodiments)
        ):
            raise ConfigError(f"embodiments must be a non-empty list of names or null, got {self.embodiments!r}")
        if self.embodiments is not None:
            object.__setattr__(self, "embodiments", list(self.embodiments))  # frozen: YAML's lists, also from tuples
        check_number("trunk_dropout", self.trunk_dropout, 0.0, 1.0)
        for name in ("batch_size", "steps", "eval_every", "eval_batches", "checkpoint_every", "log_every"):
            check_int(name, getattr(self, name))
        check_int("num_workers", self.num_workers, allow_zero=True)
        if self.replan_every is not None:
            check_int("replan_every", self.replan_every)
        if self.ema_decay is not None:
            check_number("ema_decay", self.ema_decay, 0.0, 1.0)
            if not 0.0 < self.ema_decay < 1.0:
                raise ConfigError(f"ema_decay must be in (0, 1) or null, got {self.ema_decay!r}")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool):
            raise ConfigError(f"seed must be an integer, got {self.seed!r}")
        check_choice("precision", self.precision, typing.get_args(Precision))
        check_choice("device", self.device, typing.get_args(Device))
        for name in ("channels_last", "cotrain", "keep_checkpoints"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{name} must be true or false, got {getattr(self, name)!r}")
        policy = self.model.config
        known = {f.name for f in dataclasses.fields(policy)}
        dropout_key = "trunk_dropout" if "trunk_dropout" in known else "dropout"
        owned: dict[str, Any] = {dropout_key: self.trunk_dropout, "channels_last": self.channels_last}
        policy = dataclasses.replace(policy, **{k: v for k, v in owned.items() if k in known})
        object.__setattr__(self, "model", dataclasses.replace(self.model, config=policy))  # frozen: resolved once

    def to_dict(self) -> dict[str, Any]:
        """A plain, JSON/YAML-ready mapping; ``train_config(cfg.to_dict()) == cfg``."""
        return to_dict(self)


def config_changes(old: Mapping[str, Any], new: Mapping[str, Any], where: str = "") -> list[tuple[str, Any, Any]]:
    """``(dotted key, old value, new value)`` of every leaf that differs between two plain config mappings."""
    changes = []
    for key in sorted({*old, *new}, key=str):
        path = f"{where}.{key}" if where else str(key)
        a, b = old.get(key), new.get(key)
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            changes += config_changes(a, b, path)
        elif a != b:
            changes.append((path, a, b))
    return changes


def train_config(raw: Mapping[str, Any]) -> TrainConfig:
    """``TrainConfig`` from a plain mapping (strict: ``human2locoman.config.from_dict``)."""
    return from_dict(TrainConfig, raw)


class YamlLoader(yaml.SafeLoader):
    """Safe YAML that also reads ``1e-4`` (no dot, as people write learning rates) as a float."""


YamlLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def load_yaml(text: str) -> Any:
    """Parse YAML text with :class:`YamlLoader`."""
    return yaml.load(text, Loader=YamlLoader)


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"optimizer.lr=1e-4"`` -> ``(["optimizer", "lr"], 0.0001)``; the value is read as a YAML scalar."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ConfigError(f"--set expects key=value, got {text!r}")
    try:
        parsed = load_yaml(value) if value.strip() else None
    except yaml.YAMLError:
        raise ConfigError(f"--set {key}: cannot read value {value!r}") from None
    return key.strip().split("."), parsed


def apply_overrides(raw: Mapping[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """A copy of ``raw`` with each ``key.path=value`` override set (intermediate mappings are created)."""
    out = copy.deepcopy(dict(raw))
    for text in overrides:
        path, value = parse_override(text)
        node = out
        for i, part in enumerate(path[:-1]):
            child = node.setdefault(part, {})
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise ConfigError(f"--set {text}: '{'.'.join(path[: i + 1])}' is not a mapping")
            node = child
        node[path[-1]] = value
    return out
