"""From a checkpoint directory to the deployable policy of one of its robot embodiments."""

from __future__ import annotations

from pathlib import Path

from human2locoman.embodiments import Embodiment
from human2locoman.errors import ConfigError
from human2locoman.policy.inference import InferencePolicy


def robot_embodiment(checkpoint: str | Path, name: str | None = None) -> Embodiment:
    """The checkpoint's robot embodiment ``name``, or its only one when ``name`` is None."""
    from human2locoman.training.checkpoint import embodiments_of, read_meta

    embodiments = embodiments_of(read_meta(checkpoint))
    robots = sorted(n for n, e in embodiments.items() if e.body == "locoman")
    if name is not None:
        if name not in robots:
            raise ConfigError(f"--embodiment {name}: {checkpoint} has robot embodiments {robots}")
        return embodiments[name]
    if len(robots) != 1:
        raise ConfigError(f"{checkpoint} has robot embodiments {robots}: choose one with --embodiment")
    return embodiments[robots[0]]


def load_inference(
    checkpoint: str | Path, embodiment: str, device: str = "cpu", threads: int | None = None
) -> InferencePolicy:
    """The checkpoint's policy for ``embodiment`` with its statistics and image sizes; ``threads``: torch
    intra-op threads (None: leave torch's setting)."""
    import torch

    from human2locoman.policy.base import Policy
    from human2locoman.training.checkpoint import image_sizes_of, load_policy, relative_actions_of, statistics_of

    if threads is not None:
        torch.set_num_threads(threads)
    policy, meta = load_policy(checkpoint, device=device)
    assert isinstance(policy, Policy), "the policy registry builds Policy modules"
    return InferencePolicy(
        policy,
        statistics_of(meta),
        embodiment,
        image_sizes_of(meta),
        device,
        relative_actions=relative_actions_of(meta),
    )
