"""ProcessPolicy: the policy runs in a spawned child; chunks and user errors come back."""

from __future__ import annotations

import functools
from collections.abc import Mapping

import numpy as np
import pytest

from human2locoman.deploy.policy_process import PolicyProcessError, ProcessPolicy
from human2locoman.errors import DataError


class EchoPolicy:
    """Chunks whose gripper column is the observed gripper plus the offset; a NaN body is a user error."""

    def __init__(self, offset: float) -> None:
        self.offset = offset

    def predict_chunk(self, observation: Mapping) -> dict[str, np.ndarray]:
        proprio = observation["proprio"]
        if not np.isfinite(proprio["body"]).all():
            raise DataError("observation", "holds NaN", "proprio/body")
        return {"gripper": np.tile(proprio["gripper"] + self.offset, (3, 1)), "view": observation["images"]["main"]}


def make_echo(offset: float) -> EchoPolicy:
    return EchoPolicy(offset)


def failing_factory() -> EchoPolicy:
    raise DataError("ckpt", "checkpoint directory not found")


def test_a_process_policy_answers_and_reports_user_errors() -> None:
    policy = ProcessPolicy(functools.partial(make_echo, 0.5))
    image = np.full((4, 6, 3), 9, dtype=np.uint8)
    observation = {"images": {"main": image}, "proprio": {"body": np.zeros(6), "gripper": np.array([0.1, 0.2])}}
    chunk = policy.predict_chunk({**observation, "other": {"ignored": np.zeros(1)}})
    np.testing.assert_allclose(chunk["gripper"], [[0.6, 0.7]] * 3)
    np.testing.assert_array_equal(chunk["view"], image)
    with pytest.raises(PolicyProcessError, match="proprio/body: holds NaN"):
        policy.predict_chunk({**observation, "proprio": {"body": np.full(6, np.nan), "gripper": np.zeros(2)}})
    np.testing.assert_allclose(policy.predict_chunk(observation)["gripper"][0], [0.6, 0.7])  # still serving
    policy.close()


def test_a_factory_error_is_a_clean_start_error() -> None:
    with pytest.raises(PolicyProcessError, match="checkpoint directory not found"):
        ProcessPolicy(failing_factory)
