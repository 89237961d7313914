"""InferencePolicy: raw observation in, physical action chunk out, with the dataset's preprocessing."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import CHUNK, IMAGE_SIZES

from human2locoman.data import representation
from human2locoman.data.statistics import ModalityStats, Statistics
from human2locoman.data.transforms import normalize_image, resize
from human2locoman.embodiments import default_registry
from human2locoman.errors import DataError
from human2locoman.policy.inference import InferencePolicy
from human2locoman.training import checkpoint

NAME = "locoman_unimanual_right"


def _statistics(seed: int = 0) -> Statistics:
    rng = np.random.default_rng(seed)
    embodiment = default_registry()[NAME]
    stats = {}
    for kind, layouts in (("obs", embodiment.modalities.proprio), ("action", embodiment.modalities.actions)):
        for layout in layouts:
            dim = representation.learning_dim(layout)
            mean = rng.normal(size=dim).astype(np.float32)
            std = rng.uniform(0.5, 2.0, size=dim).astype(np.float32)
            stats[f"{kind}.{layout.name}"] = ModalityStats(mean=mean, std=std, frames=10)
    return Statistics({NAME: stats}, std_floor=1e-2)


def _observation(rng: np.random.Generator) -> dict[str, dict[str, np.ndarray]]:
    return {
        "images": {
            "main": rng.integers(0, 256, size=(48, 96, 3), dtype=np.uint8),
            "wrist": rng.integers(0, 256, size=(40, 30, 3), dtype=np.uint8),
        },
        "proprio": {
            "body": rng.uniform(-0.5, 0.5, 6),
            "eef": rng.uniform(-0.5, 0.5, 12),
            "eef_to_body": rng.uniform(-0.5, 0.5, 12),
            "gripper": rng.uniform(0, 1, 2),
        },
    }


@pytest.fixture
def runner(make_policy: Callable) -> InferencePolicy:
    return InferencePolicy(make_policy("mxt", [NAME]), _statistics(), NAME, IMAGE_SIZES)


def test_preprocessing_is_the_datasets(runner: InferencePolicy) -> None:
    observation = _observation(np.random.default_rng(0))
    batch = runner.preprocess(observation)
    main = normalize_image(resize(observation["images"]["main"], IMAGE_SIZES["main"]))
    np.testing.assert_array_equal(batch["obs.main"][0].numpy(), main)
    layout = default_registry()[NAME].modalities.proprio_layout("eef")
    expected = runner.statistics.normalize(
        NAME, "obs.eef", representation.encode(layout, observation["proprio"]["eef"])
    )
    np.testing.assert_allclose(batch["obs.eef"][0].numpy(), expected, rtol=1e-6, atol=1e-6)
    assert batch["obs.wrist"].shape == (1, 3, *IMAGE_SIZES["wrist"])


def test_chunk_is_in_physical_units(runner: InferencePolicy) -> None:
    chunk = runner.predict_chunk(_observation(np.random.default_rng(1)))
    assert {m: v.shape for m, v in chunk.items()} == {"body": (CHUNK, 6), "eef": (CHUNK, 12), "gripper": (CHUNK, 2)}
    embodiment = default_registry()[NAME]
    for modality, values in chunk.items():
        assert np.isfinite(values).all()
        assert (values[:, ~embodiment.action_masks[modality]] == 0).all()
    assert np.abs(chunk["eef"][:, 3:6]).max() <= np.pi


def test_postprocess_inverts_the_dataset_normalisation(runner: InferencePolicy) -> None:
    rng = np.random.default_rng(2)
    layout = default_registry()[NAME].modalities.action_layout("eef")
    raw = np.concatenate([rng.uniform(-0.5, 0.5, (CHUNK, 3)), rng.uniform(-1.0, 1.0, (CHUNK, 3))], axis=1)
    raw = np.concatenate([raw, np.zeros((CHUNK, 6))], axis=1)
    normalized = runner.statistics.normalize(NAME, "action.eef", representation.encode(layout, raw))
    np.testing.assert_allclose(runner.postprocess("eef", normalized), raw, atol=1e-5)


def test_bf16_backbones_run(make_policy: Callable) -> None:
    policy = make_policy("mxt", [NAME])
    fp32 = InferencePolicy(policy, _statistics(), NAME, IMAGE_SIZES)
    bf16 = InferencePolicy(policy, _statistics(), NAME, IMAGE_SIZES, bf16=True)
    observation = _observation(np.random.default_rng(3))
    a, b = fp32.predict_chunk(observation), bf16.predict_chunk(observation)
    assert a.keys() == b.keys() and all(np.isfinite(v).all() for v in b.values())
    assert np.abs(a["gripper"] - b["gripper"]).max() < 1.0


def test_bad_observations_name_the_key(runner: InferencePolicy) -> None:
    observation = _observation(np.random.default_rng(4))
    del observation["images"]["wrist"]
    with pytest.raises(DataError, match="images/wrist"):
        runner.predict_chunk(observation)
    observation = _observation(np.random.default_rng(4))
    observation["proprio"]["body"][2] = np.nan
    with pytest.raises(DataError, match="proprio/body"):
        runner.predict_chunk(observation)
    observation = _observation(np.random.default_rng(4))
    observation["proprio"]["eef"] = np.zeros(6)
    with pytest.raises(DataError, match="proprio/eef"):
        runner.predict_chunk(observation)
    observation["images"] = {"main": np.zeros((8, 8), dtype=np.uint8)}
    with pytest.raises(DataError, match="images/main"):
        runner.predict_chunk(observation)


def test_embodiment_must_be_the_policys(make_policy: Callable) -> None:
    with pytest.raises(Exception, match="human_bimanual"):
        InferencePolicy(make_policy("mxt", [NAME]), _statistics(), "human_bimanual", IMAGE_SIZES)
    assert torch.get_num_threads() == 1


def test_from_checkpoint_matches_the_policy_it_saved(tmp_path: Path, make_policy: Callable) -> None:
    policy = make_policy("mxt", [NAME])
    statistics = _statistics()
    meta = checkpoint.CheckpointMeta(
        model_name="mxt",
        model_config=policy.config.to_dict(),
        train_config={},
        embodiments=checkpoint.embodiment_specs([default_registry()[NAME]]),
        statistics=statistics.to_dict(),
        image_sizes={view: list(size) for view, size in IMAGE_SIZES.items()},
        chunk_size=CHUNK,
        step=0,
        seed=0,
    )
    checkpoint.save_checkpoint(tmp_path / "last", policy, meta)
    loaded = InferencePolicy.from_checkpoint(tmp_path / "last", NAME)
    direct = InferencePolicy(policy, statistics, NAME, IMAGE_SIZES)
    observation = _observation(np.random.default_rng(5))
    for modality, values in direct.predict_chunk(observation).items():
        np.testing.assert_allclose(loaded.predict_chunk(observation)[modality], values, atol=1e-6)


def test_relative_actions_get_the_observation_added_back(make_policy: Callable) -> None:
    policy = make_policy("mxt", [NAME])
    statistics = _statistics()
    absolute = InferencePolicy(policy, statistics, NAME, IMAGE_SIZES)
    relative = InferencePolicy(policy, statistics, NAME, IMAGE_SIZES, relative_actions=("eef",))
    observation = _observation(np.random.default_rng(3))
    got, plain = relative.predict_chunk(observation), absolute.predict_chunk(observation)
    np.testing.assert_array_equal(got["gripper"], plain["gripper"])
    right_xyz = slice(0, 3)  # positions add exactly; rotations add in rot6d, before the Gram-Schmidt of decode
    expected = plain["eef"][:, right_xyz] + observation["proprio"]["eef"][right_xyz]
    np.testing.assert_allclose(got["eef"][:, right_xyz], expected, atol=1e-5)
    assert not np.allclose(got["eef"][:, 3:6], plain["eef"][:, 3:6])
