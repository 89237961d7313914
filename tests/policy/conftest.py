"""Fixtures of the policy tests: tiny configs and random batches in the dataset's sample format."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import pytest
import torch

from human2locoman.data.representation import encode_mask, learning_dim
from human2locoman.embodiments import Embodiment, default_registry
from human2locoman.policy.base import Policy
from human2locoman.policy.registry import build_policy

IMAGE_SIZES = {"main": (16, 32), "wrist": (16, 16)}
CHUNK = 5
TINY_CONFIGS: dict[str, dict[str, Any]] = {
    "mxt": {
        "hidden_dim": 32,
        "trunk_encoder_layers": 1,
        "trunk_decoder_layers": 2,
        "trunk_feedforward_dim": 64,
        "trunk_heads": 4,
        "trunk_dropout": 0.0,
        "tokenizer_heads": 2,
        "tokenizer_head_dim": 16,
        "tokenizer_dropout": 0.0,
        "image_tokens": {"main": 4, "wrist": 2},
        "proprio_tokens": {"body": 2, "eef": 2, "eef_to_body": 2, "gripper": 2},
        "proprio_mlp_widths": [32, 32],
        "proprio_feature_tokens": 2,
        "detokenizer_tokens": 2,
        "detokenizer_heads": 2,
        "detokenizer_head_dim": 8,
        "detokenizer_dropout": 0.0,
    },
    "hpt": {
        "hidden_dim": 32,
        "trunk_blocks": 2,
        "trunk_feedforward_dim": 64,
        "trunk_heads": 4,
        "trunk_dropout": 0.0,
        "stem_mlp_widths": [32],
        "image_tokens": 4,
        "state_tokens": 4,
        "state_feature_tokens": 2,
        "stem_heads": 2,
        "stem_head_dim": 16,
        "stem_dropout": 0.0,
        "head_heads": 2,
        "head_head_dim": 16,
        "head_dropout": 0.0,
    },
    "hit": {
        "hidden_dim": 32,
        "encoder_layers": 1,
        "decoder_layers": 1,
        "heads": 4,
        "feedforward_dim": 64,
        "dropout": 0.0,
    },
}
TINY_CONFIGS["mxt_agg"] = TINY_CONFIGS["mxt"]
POLICIES = sorted(TINY_CONFIGS)


def tiny_config(name: str) -> dict[str, Any]:
    return dict(TINY_CONFIGS[name])


def random_sample_batch(
    embodiment: Embodiment,
    batch_size: int,
    generator: torch.Generator,
    chunk: int = CHUNK,
    image_sizes: dict[str, tuple[int, int]] = IMAGE_SIZES,
) -> dict[str, torch.Tensor]:
    """One embodiment's batch ``{key: (B, ...)}`` as the dataset makes it: masked dims are 0."""
    out: dict[str, torch.Tensor] = {}
    for view in embodiment.images:
        out[f"obs.{view}"] = torch.randn(batch_size, 3, *image_sizes[view], generator=generator)
    for layout in embodiment.modalities.proprio:
        mask = torch.from_numpy(encode_mask(layout, embodiment.proprio_masks[layout.name]))
        out[f"obs.{layout.name}"] = torch.randn(batch_size, learning_dim(layout), generator=generator) * mask
        out[f"mask.obs.{layout.name}"] = mask.expand(batch_size, -1).clone()
    for layout in embodiment.modalities.actions:
        mask = torch.from_numpy(encode_mask(layout, embodiment.action_masks[layout.name]))
        out[f"action.{layout.name}"] = torch.randn(batch_size, chunk, learning_dim(layout), generator=generator) * mask
        out[f"mask.action.{layout.name}"] = mask.expand(batch_size, -1).clone()
    is_pad = torch.zeros(batch_size, chunk, dtype=torch.bool)
    is_pad[0, chunk - 2 :] = True
    out["is_pad"] = is_pad
    out["episode"] = torch.arange(batch_size)
    out["frame"] = torch.zeros(batch_size, dtype=torch.int64)
    return out


@pytest.fixture(autouse=True)
def one_torch_thread() -> Iterator[None]:
    """Tiny tensors: thread hand-offs cost more than they save on a shared 2-core machine."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture
def make_batch() -> Callable[..., dict[str, dict[str, torch.Tensor]]]:
    """``make_batch(["human_bimanual", ...], batch_size=2, seed=0)`` -> ``{embodiment: sample batch}``."""

    def make(
        names: list[str], batch_size: int = 2, seed: int = 0, image_sizes: dict[str, tuple[int, int]] = IMAGE_SIZES
    ) -> dict[str, dict[str, torch.Tensor]]:
        generator = torch.Generator().manual_seed(seed)
        registry = default_registry()
        return {n: random_sample_batch(registry[n], batch_size, generator, image_sizes=image_sizes) for n in names}

    return make


@pytest.fixture
def make_policy() -> Callable[..., Policy]:
    """``make_policy("mxt", ["human_bimanual"], image_sizes=..., **overrides)``: a tiny policy, seeded."""

    def make(
        name: str,
        embodiments: list[str] | list[Embodiment],
        image_sizes: dict[str, tuple[int, int]] = IMAGE_SIZES,
        **overrides: Any,
    ) -> Policy:
        torch.manual_seed(0)
        registry = default_registry()
        resolved = [registry[e] if isinstance(e, str) else e for e in embodiments]
        config = {**tiny_config(name), **overrides}
        return build_policy(name, config, embodiments=resolved, image_sizes=image_sizes, chunk_size=CHUNK)

    return make
