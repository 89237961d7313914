"""The on-disk (xyz + rpy) <-> learning (xyz + rot6d) converter and its mask conversion."""

from __future__ import annotations

import numpy as np
import pytest

from human2locoman import geometry
from human2locoman.data.representation import decode, encode, encode_mask, learning_dim
from human2locoman.embodiments import ModalityLayout, default_registry

MODALITIES = default_registry().modalities
LAYOUTS = {f"proprio.{m.name}": m for m in MODALITIES.proprio} | {f"action.{m.name}": m for m in MODALITIES.actions}
EXPECTED_DIMS = {"body": 9, "eef": 18, "eef_to_body": 18, "gripper": 2}


def random_raw(layout: ModalityLayout, shape: tuple[int, ...], seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    parts = []
    for block in layout.blocks:
        if block.kind == "pose":
            parts += [rng.normal(size=(*shape, 3)), rng.uniform(-np.pi, np.pi, size=(*shape, 3))]
        else:
            parts.append(rng.uniform(0.01, 1.8, size=(*shape, 1)))
    return np.concatenate(parts, axis=-1)


@pytest.mark.parametrize("key", sorted(LAYOUTS))
def test_round_trip(key: str) -> None:
    layout = LAYOUTS[key]
    raw = random_raw(layout, (4, 7))
    learned = encode(layout, raw)
    assert learned.shape == (4, 7, learning_dim(layout)) and learned.dtype == np.float32
    assert learning_dim(layout) == EXPECTED_DIMS[layout.name]
    back = decode(layout, learned)
    assert back.shape == raw.shape
    start = 0
    for block in layout.blocks:
        original, decoded = raw[..., start : start + block.dim], back[..., start : start + block.dim]
        if block.kind == "pose":
            np.testing.assert_allclose(decoded[..., :3], original[..., :3], atol=1e-6)
            angle = geometry.rotation_angle(
                geometry.rpy_to_matrix(decoded[..., 3:]), geometry.rpy_to_matrix(original[..., 3:])
            )
            assert angle.max() < 1e-3  # float32 storage
        else:
            np.testing.assert_allclose(decoded, original, atol=1e-6)
        start += block.dim


def test_rotation_is_continuous_across_plus_minus_pi() -> None:
    layout = MODALITIES.proprio_layout("body")
    below = np.array([0.0, 0.0, 0.0, np.pi - 1e-4, 0.0, 0.0])
    above = np.array([0.0, 0.0, 0.0, -np.pi + 1e-4, 0.0, 0.0])
    assert abs(below[3] - above[3]) > 6.0
    assert np.abs(encode(layout, below) - encode(layout, above)).max() < 1e-3


def test_encoded_rotation_is_the_first_two_matrix_columns() -> None:
    layout = MODALITIES.action_layout("body")
    raw = np.array([0.1, 0.2, 0.3, 0.4, -0.5, 2.0])
    matrix = geometry.rpy_to_matrix(raw[3:])
    np.testing.assert_allclose(encode(layout, raw), np.concatenate([raw[:3], matrix[:, 0], matrix[:, 1]]), atol=1e-6)


def test_mask_conversion_for_every_embodiment() -> None:
    for name in default_registry().names():
        e = default_registry()[name]
        for kind, masks, layout_of in (
            ("proprio", e.proprio_masks, MODALITIES.proprio_layout),
            ("action", e.action_masks, MODALITIES.action_layout),
        ):
            for modality, raw_mask in masks.items():
                layout = layout_of(modality)
                learned = encode_mask(layout, raw_mask)
                assert learned.shape == (learning_dim(layout),) and learned.dtype == bool, (name, kind, modality)
                assert learned.sum() >= raw_mask.sum()


def test_mask_conversion_rules() -> None:
    body = MODALITIES.action_layout("body")
    np.testing.assert_array_equal(encode_mask(body, [0, 0, 0, 1, 1, 1]), [0, 0, 0] + [1] * 6)
    np.testing.assert_array_equal(encode_mask(body, [1, 1, 1, 0, 0, 0]), [1, 1, 1] + [0] * 6)
    np.testing.assert_array_equal(encode_mask(body, [0, 0, 0, 0, 1, 0]), [0, 0, 0] + [1] * 6)
    eef = MODALITIES.action_layout("eef")
    np.testing.assert_array_equal(encode_mask(eef, [1] * 6 + [0] * 6), [1] * 9 + [0] * 9)
    gripper = MODALITIES.action_layout("gripper")
    np.testing.assert_array_equal(encode_mask(gripper, [0, 1]), [0, 1])
