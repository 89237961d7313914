"""A recorded episode as a policy: its actions, chunk after chunk, through the policy runner.

The oracle check of the execution path: a demonstration's own actions replayed through the evaluation's
closed loop (``evaluation.rollout.closed_loop``) on the demonstration's seed must succeed as the
demonstration did. A policy that fails where its replay succeeds has a learning problem, not an execution one.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from human2locoman.errors import ConfigError
from human2locoman.teleop.robots import Observation


class ReplayPolicy:
    """``predict_chunk`` returns the next ``chunk_size`` recorded actions, ignoring the observation.

    ``actions``: ``{modality: (T, raw_dim)}`` in physical units. The n-th call returns steps
    ``n * chunk_size ..`` (the last action repeated past the end), so the runner must re-plan every
    ``chunk_size`` steps and run synchronously; one replay drives one rollout.
    """

    def __init__(self, actions: Mapping[str, np.ndarray], chunk_size: int) -> None:
        lengths = {int(np.shape(a)[0]) for a in actions.values()}
        if not actions or len(lengths) != 1 or 0 in lengths:
            raise ConfigError(f"replay: actions must be non-empty (T, D) arrays of one length, got {sorted(lengths)}")
        if chunk_size < 1:
            raise ConfigError(f"replay: chunk_size must be >= 1, got {chunk_size}")
        self.actions = {m: np.asarray(a, dtype=np.float64) for m, a in actions.items()}
        self.length = lengths.pop()
        self.chunk_size = chunk_size
        self.calls = 0

    def predict_chunk(self, observation: Observation) -> dict[str, np.ndarray]:
        """``{modality: (chunk_size, raw_dim)}``: the recorded actions of the next chunk."""
        steps = np.arange(self.calls * self.chunk_size, (self.calls + 1) * self.chunk_size)
        self.calls += 1
        rows = np.minimum(steps, self.length - 1)
        return {m: a[rows] for m, a in self.actions.items()}
