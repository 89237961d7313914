"""The training dataset: chunks and padding, normalisation, masks, images, split, errors."""

from __future__ import annotations

import logging
from pathlib import Path

import h5py
import numpy as np
import pytest
import torch

from human2locoman.data import representation
from human2locoman.data.dataset import DataConfig, SampleKey
from human2locoman.data.episode import EpisodeFile, write_episode
from human2locoman.data.loader import build_loaders, load_records, split_episodes
from human2locoman.data.synthetic import make_episode, write_dataset
from human2locoman.data.transforms import IMAGENET_MEAN, IMAGENET_STD, Augmentation, normalize_image
from human2locoman.embodiments import default_registry
from human2locoman.errors import ConfigError, DataError

SIZES = {"main": (8, 16), "wrist": (8, 8)}
ROBOT = "locoman_unimanual_right"
HUMAN = "human_unimanual_right"


def config(**overrides: object) -> DataConfig:
    options: dict[str, object] = {"chunk_size": 6, "image_sizes": SIZES, "val_fraction": 0.0}
    options.update(overrides)
    return DataConfig(**options)


def write(directory: Path, embodiment: str = ROBOT, episodes: int = 2, length: int = 20, seed: int = 0) -> Path:
    write_dataset(directory, embodiment, episodes, length, image_size=(16, 32), seed=seed)
    return directory


def expected_learning(path: Path, group: str, modality: str) -> np.ndarray:
    """``(T, D)`` learning representation of a raw stream of ``path``."""
    with EpisodeFile(path) as episode:
        proprio, actions, _, _ = episode.vectors()
    modalities = default_registry().modalities
    if group == "obs":
        return representation.encode(modalities.proprio_layout(modality), proprio[modality])
    return representation.encode(modalities.action_layout(modality), actions[modality])


@pytest.mark.parametrize("t", [0, 7, 16, 19])
def test_chunk_starts_at_t_and_pads_with_last_action(tmp_path: Path, t: int) -> None:
    directory = write(tmp_path / "robot", episodes=1, length=20)
    loaders = build_loaders([directory], config(cache="off"), batch_size=2, num_workers=0, seed=0, progress=False)
    dataset, stats = loaders.train_dataset, loaders.statistics
    sample = dataset[t]
    h = dataset.chunk_size
    assert sample["frame"].item() == t and sample["episode"].item() == 0
    expected_pad = np.arange(t, t + h) >= 20
    np.testing.assert_array_equal(sample["is_pad"].numpy(), expected_pad)
    assert sample["is_pad"].dtype == torch.bool
    path = dataset.records[0].path
    for modality in ("body", "eef", "gripper"):
        key = f"action.{modality}"
        mask = sample[f"mask.{key}"].numpy()
        normalised = stats.normalize(ROBOT, key, expected_learning(path, "action", modality)) * mask
        rows = np.minimum(np.arange(t, t + h), 19)
        np.testing.assert_allclose(sample[key].numpy(), normalised[rows], atol=1e-6, err_msg=key)
        np.testing.assert_allclose(sample[key].numpy()[0], normalised[t], atol=1e-6)
    for modality in ("body", "eef", "eef_to_body", "gripper"):
        key = f"obs.{modality}"
        mask = sample[f"mask.{key}"].numpy()
        normalised = stats.normalize(ROBOT, key, expected_learning(path, "obs", modality)) * mask
        np.testing.assert_allclose(sample[key].numpy(), normalised[t], atol=1e-6, err_msg=key)


def test_sample_shapes_follow_the_contract(tmp_path: Path) -> None:
    robot, human = write(tmp_path / "robot"), write(tmp_path / "human", HUMAN)
    loaders = build_loaders([robot, human], config(), batch_size=2, num_workers=0, seed=0, progress=False)
    dataset = loaders.train_dataset
    by_embodiment = {dataset.records[dataset.locate(i)[0]].embodiment: dataset[i] for i in (0, len(dataset) - 1)}
    robot_sample, human_sample = by_embodiment[ROBOT], by_embodiment[HUMAN]
    assert robot_sample["obs.main"].shape == (3, 8, 16) and robot_sample["obs.wrist"].shape == (3, 8, 8)
    assert "obs.wrist" not in human_sample and human_sample["obs.main"].shape == (3, 8, 16)
    dims = {"body": 9, "eef": 18, "eef_to_body": 18, "gripper": 2}
    for sample in (robot_sample, human_sample):
        for modality, dim in dims.items():
            assert sample[f"obs.{modality}"].shape == (dim,)
            assert sample[f"mask.obs.{modality}"].shape == (dim,)
            assert sample[f"obs.{modality}"].dtype == torch.float32
        for modality in ("body", "eef", "gripper"):
            assert sample[f"action.{modality}"].shape == (6, dims[modality])
        assert sample["episode"].dtype == torch.int64 and sample["episode"].shape == ()
    assert loaders.embodiments == sorted([ROBOT, HUMAN])


def test_masked_dims_are_zero(tmp_path: Path) -> None:
    robot, human = write(tmp_path / "robot"), write(tmp_path / "human", HUMAN)
    loaders = build_loaders([robot, human], config(), batch_size=2, num_workers=0, seed=0, progress=False)
    dataset = loaders.train_dataset
    for index in (0, 5, len(dataset) - 1):
        sample = dataset[index]
        embodiment = default_registry()[dataset.records[dataset.locate(index)[0]].embodiment]
        layouts = embodiment.modalities
        for modality in ("body", "eef", "gripper"):
            mask = representation.encode_mask(layouts.action_layout(modality), embodiment.action_masks[modality])
            np.testing.assert_array_equal(sample[f"mask.action.{modality}"].numpy(), mask)
            assert (sample[f"action.{modality}"].numpy()[:, ~mask] == 0).all()
            assert (sample[f"action.{modality}"].numpy()[:, mask] != 0).any()
        for modality in ("body", "eef", "eef_to_body", "gripper"):
            mask = representation.encode_mask(layouts.proprio_layout(modality), embodiment.proprio_masks[modality])
            np.testing.assert_array_equal(sample[f"mask.obs.{modality}"].numpy(), mask)
            assert (sample[f"obs.{modality}"].numpy()[~mask] == 0).all()
    robot_body_mask = dataset[0]["mask.action.body"].numpy()
    assert not robot_body_mask[:3].any() and robot_body_mask[3:].all()


def test_imagenet_normalisation_of_a_pure_colour_frame(tmp_path: Path) -> None:
    colour = np.array([255, 0, 128], dtype=np.uint8)
    episode = make_episode(ROBOT, 4, image_size=(16, 32))
    for view, frames in episode.images.items():
        episode.images[view] = np.broadcast_to(colour, frames.shape).copy()
    write_episode(tmp_path / "raw" / "episode_0.hdf5", episode, compress=False)
    loaders = build_loaders([tmp_path / "raw"], config(), batch_size=2, num_workers=0, seed=0, progress=False)
    sample = loaders.train_dataset[2]
    expected = (colour / 255.0 - IMAGENET_MEAN) / IMAGENET_STD
    for view in ("main", "wrist"):
        image = sample[f"obs.{view}"].numpy()
        assert image.dtype == np.float32
        np.testing.assert_allclose(image, np.broadcast_to(expected[:, None, None], image.shape), atol=1e-5)


def test_augmentation_derives_from_seed_epoch_and_index(tmp_path: Path) -> None:
    directory = write(tmp_path / "robot", episodes=1)
    options = config(color_jitter=0.4, random_crop=0.75)
    augmented = build_loaders([directory], options, batch_size=2, num_workers=0, seed=3, progress=False)
    again = build_loaders([directory], options, batch_size=2, num_workers=0, seed=3, progress=False)
    plain = build_loaders([directory], config(), batch_size=2, num_workers=0, seed=3, progress=False)
    first = augmented.train_dataset[SampleKey(4, 0)]["obs.main"]
    assert torch.equal(first, again.train_dataset[SampleKey(4, 0)]["obs.main"])
    assert not torch.equal(first, augmented.train_dataset[SampleKey(4, 1)]["obs.main"])
    assert not torch.equal(first, plain.train_dataset[4]["obs.main"])
    assert torch.equal(
        plain.train_dataset[SampleKey(4, 0)]["obs.main"], plain.train_dataset[SampleKey(4, 5)]["obs.main"]
    )


def test_validation_has_no_augmentation(tmp_path: Path) -> None:
    directory = write(tmp_path / "robot", episodes=4)
    options = config(color_jitter=0.4, random_crop=0.75, val_fraction=0.25)
    loaders = build_loaders([directory], options, batch_size=2, num_workers=0, seed=0, progress=False)
    plain = build_loaders([directory], config(val_fraction=0.25), batch_size=2, num_workers=0, seed=0, progress=False)
    assert loaders.val_dataset is not None and plain.val_dataset is not None
    assert torch.equal(loaders.val_dataset[SampleKey(3, 2)]["obs.main"], plain.val_dataset[3]["obs.main"])


def test_split_is_episode_level_stratified_and_seeded(tmp_path: Path) -> None:
    robot = write(tmp_path / "robot", episodes=10)
    human = write(tmp_path / "human", HUMAN, episodes=5)
    records = load_records([robot, human], default_registry())
    splits = {}
    for seed in range(4):
        train, val = split_episodes(records, [robot, human], 0.3, seed)
        train_paths, val_paths = {r.path for r in train}, {r.path for r in val}
        assert not train_paths & val_paths
        assert train_paths | val_paths == {r.path for r in records}
        assert sum(r.embodiment == ROBOT for r in val) == 3 and sum(r.embodiment == HUMAN for r in val) == 2
        again = split_episodes(records, [robot, human], 0.3, seed)[1]
        assert [r.path for r in again] == [r.path for r in val]
        splits[seed] = frozenset(val_paths)
    assert len(set(splits.values())) > 1


def test_split_of_a_directory_ignores_the_others(tmp_path: Path) -> None:
    robot = write(tmp_path / "robot", episodes=6)
    human = write(tmp_path / "human", HUMAN, episodes=6)
    alone = split_episodes(load_records([robot], default_registry()), [robot], 0.5, 1)[1]
    together = split_episodes(load_records([human, robot], default_registry()), [human, robot], 0.5, 1)[1]
    assert {r.path for r in alone} == {r.path for r in together if r.embodiment == ROBOT}


def test_single_episode_stays_in_training(tmp_path: Path) -> None:
    directory = write(tmp_path / "robot", episodes=1)
    loaders = build_loaders([directory], config(val_fraction=0.5), batch_size=2, num_workers=0, seed=0, progress=False)
    assert loaders.val is None and loaders.val_dataset is None
    assert len(loaders.train_dataset) == 20


def test_embodiment_restriction(tmp_path: Path) -> None:
    robot, human = write(tmp_path / "robot"), write(tmp_path / "human", HUMAN)
    loaders = build_loaders([robot, human], config(), 2, 0, 0, embodiments=[HUMAN], progress=False)
    assert loaders.embodiments == [HUMAN]
    assert {r.embodiment for r in loaders.train_dataset.records} == {HUMAN}
    with pytest.raises(ConfigError, match="human_bimanual"):
        build_loaders([robot, human], config(), 2, 0, 0, embodiments=["human_bimanual"], progress=False)
    with pytest.raises(ConfigError, match="unknown embodiment"):
        build_loaders([robot], config(), 2, 0, 0, embodiments=["octopus"], progress=False)


def test_missing_empty_and_file_directories_are_data_errors(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "notes.txt").write_text("not an episode")
    (tmp_path / "file.txt").write_text("x")
    for path, message in (
        (tmp_path / "missing", "no such directory"),
        (tmp_path / "empty", "no episode files"),
        (tmp_path / "file.txt", "not a directory"),
    ):
        with pytest.raises(DataError, match=message) as info:
            build_loaders([path], config(), 2, 0, 0, progress=False)
        assert str(path) in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(ConfigError, match="no dataset directories"):
        build_loaders([], config(), 2, 0, 0, progress=False)


def test_bad_episode_is_named_or_skipped(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    directory = write(tmp_path / "robot", episodes=3)
    bad = directory / "episode_3.hdf5"
    bad.write_bytes(b"this is not an HDF5 file")
    with pytest.raises(DataError, match=r"episode_3\.hdf5"):
        build_loaders([directory], config(), 2, 0, 0, progress=False)
    with caplog.at_level(logging.WARNING):
        loaders = build_loaders([directory], config(skip_bad=True), 2, 0, 0, progress=False)
    assert len(loaders.train_dataset.records) == 3
    assert any("episode_3.hdf5" in message for message in caplog.messages)


def test_nan_in_a_stream_names_file_and_key(tmp_path: Path) -> None:
    directory = write(tmp_path / "robot", episodes=2)
    with h5py.File(directory / "episode_1.hdf5", "r+") as f:
        f["actions/eef"][3, 2] = np.nan
    with pytest.raises(DataError, match=r"episode_1\.hdf5:actions/eef: contains NaN"):
        build_loaders([directory], config(), 2, 0, 0, progress=False)


def test_config_validation() -> None:
    for bad in (
        {"chunk_size": 0},
        {"image_sizes": {"main": (0, 10)}},
        {"val_fraction": 1.0},
        {"cache": "sometimes"},
        {"color_jitter": 1.5},
        {"random_crop": 1.2},
        {"dataset_weights": (1.0, -1.0)},
        {"std_floor": 0.0},
        {"val_fraction": "x"},
        {"std_floor": "x"},
    ):
        with pytest.raises(ConfigError):
            DataConfig(**bad)
    assert DataConfig(image_sizes={"main": [4, 8]}).image_sizes == {"main": (4, 8)}


def test_view_without_training_size_and_weight_count(tmp_path: Path) -> None:
    directory = write(tmp_path / "robot", episodes=1)
    with pytest.raises(ConfigError, match=r"image_sizes\.wrist"):
        build_loaders([directory], config(image_sizes={"main": (8, 16)}), 2, 0, 0, progress=False)
    with pytest.raises(ConfigError, match="dataset_weights"):
        build_loaders([directory], config(dataset_weights=(1.0, 2.0)), 2, 0, 0, progress=False)


def test_augmentation_keeps_size_and_range() -> None:
    frame = np.random.default_rng(0).integers(0, 256, size=(12, 20, 3), dtype=np.uint8)
    augmentation = Augmentation(color_jitter=0.5, random_crop=0.6)
    out = augmentation(frame, np.random.default_rng(1))
    assert out.shape == frame.shape and out.dtype == np.float32
    assert out.min() >= 0.0 and out.max() <= 255.0
    assert not np.array_equal(out, frame.astype(np.float32))
    np.testing.assert_array_equal(out, augmentation(frame, np.random.default_rng(1)))
    np.testing.assert_array_equal(normalize_image(frame), normalize_image(frame.astype(np.float32)))
    assert not Augmentation().enabled and augmentation.enabled


def test_the_dataset_sent_to_loader_workers_holds_no_torch_tensor(tmp_path: Path) -> None:
    """Each tensor in a worker's pickled dataset costs a shared-memory file descriptor; 100+ episodes of
    per-episode tensors exceeded the forkserver's limit ("too many fds")."""
    import io
    import pickle

    loaders = build_loaders([write(tmp_path / "robot", episodes=3)], config(), batch_size=2, num_workers=0, seed=0)

    class TensorCounter(pickle.Pickler):
        tensors = 0

        def reducer_override(self, obj: object) -> object:
            if isinstance(obj, torch.Tensor):
                TensorCounter.tensors += 1
            return NotImplemented

    TensorCounter(io.BytesIO()).dump(loaders.train_dataset)
    assert TensorCounter.tensors == 0
    sample = loaders.train_dataset[0]
    assert sample["mask.obs.eef"].dtype == torch.bool and sample["mask.action.gripper"].shape == (2,)


@pytest.mark.parametrize("t", [0, 10, 17])
def test_future_images_are_the_frames_at_the_chunks_last_step(tmp_path: Path, t: int) -> None:
    data = write(tmp_path / "robot", episodes=1, length=20)
    plain = build_loaders([data], config(), batch_size=2, num_workers=0, seed=0).train_dataset
    future = build_loaders([data], config(future_images=True), batch_size=2, num_workers=0, seed=0).train_dataset
    sample, last = future[t], min(t + 6 - 1, 19)  # chunk_size 6, episode length 20
    assert "future.main" not in plain[t]
    for view in ("main", "wrist"):
        assert torch.equal(sample[f"obs.{view}"], plain[t][f"obs.{view}"])
        assert torch.equal(sample[f"future.{view}"], plain[last][f"obs.{view}"])
    if t == 0:  # synthetic frames move over time: the target is not the current frame
        assert not torch.equal(sample["future.main"], sample["obs.main"])


def test_hit_presets_ask_for_future_images() -> None:
    from human2locoman.training.config import train_config
    from human2locoman.training.presets import resolve

    assert train_config(resolve("hit-toy_collection")).data.future_images
    assert not train_config(resolve("mxt-scratch-toy_collection")).data.future_images
