"""MXT-Agg hyperparameters: MXT's, aggregated (paper Sec. IV, "MXT-Agg")."""

from __future__ import annotations

from dataclasses import dataclass

from human2locoman.policy.mxt.config import MXTConfig


@dataclass
class MXTAggConfig(MXTConfig):
    """MXT's options, with token budgets summed so the trunk sees as many tokens as MXT's.

    The one image tokenizer emits ``sum(image_tokens.values())`` tokens (24), the one proprio tokenizer
    ``sum(proprio_tokens.values())`` (16); the one detokenizer reads ``detokenizer_tokens`` per action
    modality (18) and emits every action dim.
    """
