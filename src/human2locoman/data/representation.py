"""The one converter between the on-disk and the learning representation of vector modalities.

On disk a pose block is xyz + rpy (6 values). rpy wraps at +-pi, which must never reach an l1 loss, so
learning uses xyz + the 6D rotation representation (9 values); scalar blocks are unchanged. For the
raw layouts of ``embodiments.yaml`` this gives: body 6 -> 9, eef 12 -> 18, eef_to_body 12 -> 18,
gripper 2 -> 2.

Actions may also be learned relative to the observation (``DataConfig.relative_actions``): a chunk's
actions minus the value of the same layout observed at the chunk's start (``RELATIVE_TO``), in the learning
representation, where a difference of rot6d vectors is continuous and adding it back gives a valid
rotation after ``decode``'s Gram-Schmidt.
"""

from __future__ import annotations

import numpy as np

from human2locoman import geometry
from human2locoman.embodiments import ModalityLayout
from human2locoman.errors import ConfigError

POSE_LEARN_DIM = 9
RELATIVE_TO = {"body": "body", "eef": "eef"}
"""Action modality -> the proprio modality of the same layout it can be learned relative to."""


def check_relative(modalities: object) -> tuple[str, ...]:
    """``data.relative_actions`` as a tuple of distinct names of ``RELATIVE_TO`` (else ConfigError)."""
    names = tuple(modalities) if isinstance(modalities, list | tuple) else None
    if names is None or any(n not in RELATIVE_TO for n in names) or len(set(names)) != len(names):
        raise ConfigError(
            f"data.relative_actions must be distinct names among {', '.join(RELATIVE_TO)}, got {modalities!r}"
        )
    return names


def to_relative(action: np.ndarray, observation: np.ndarray) -> np.ndarray:
    """``(..., D)`` learning-representation action minus the observation ``(..., D)`` it is relative to."""
    return (np.asarray(action, dtype=np.float32) - np.asarray(observation, dtype=np.float32)).astype(np.float32)


def from_relative(relative: np.ndarray, observation: np.ndarray) -> np.ndarray:
    """Inverse of :func:`to_relative`: ``(..., D)`` relative action + observation ``(D,)`` (broadcast)."""
    return np.asarray(relative, dtype=np.float64) + np.asarray(observation, dtype=np.float64)


def learning_dim(layout: ModalityLayout) -> int:
    """Width of the modality in the learning representation."""
    return sum(POSE_LEARN_DIM if b.kind == "pose" else b.dim for b in layout.blocks)


def encode(layout: ModalityLayout, raw: np.ndarray) -> np.ndarray:
    """``(..., raw_dim)`` xyz + rpy blocks -> ``(..., learning_dim)`` xyz + rot6d blocks (float32)."""
    raw = np.asarray(raw, dtype=np.float64)
    parts, start = [], 0
    for block in layout.blocks:
        chunk = raw[..., start : start + block.dim]
        if block.kind == "pose":
            rot = geometry.matrix_to_rot6d(geometry.rpy_to_matrix(chunk[..., 3:6]))
            parts.append(np.concatenate([chunk[..., :3], rot], axis=-1))
        else:
            parts.append(chunk)
        start += block.dim
    return np.concatenate(parts, axis=-1).astype(np.float32)


def decode(layout: ModalityLayout, learned: np.ndarray) -> np.ndarray:
    """Inverse of :func:`encode`: ``(..., learning_dim)`` -> ``(..., raw_dim)`` (float64)."""
    learned = np.asarray(learned, dtype=np.float64)
    parts, start = [], 0
    for block in layout.blocks:
        if block.kind == "pose":
            chunk = learned[..., start : start + POSE_LEARN_DIM]
            rpy = geometry.matrix_to_rpy(geometry.rot6d_to_matrix(chunk[..., 3:9]))
            parts.append(np.concatenate([chunk[..., :3], rpy], axis=-1))
            start += POSE_LEARN_DIM
        else:
            parts.append(learned[..., start : start + block.dim])
            start += block.dim
    return np.concatenate(parts, axis=-1)


def encode_mask(layout: ModalityLayout, raw_mask: np.ndarray) -> np.ndarray:
    """``(raw_dim,)`` bool -> ``(learning_dim,)`` bool; a rotation's 6 entries are used if any rpy entry is."""
    raw_mask = np.asarray(raw_mask, dtype=bool)
    parts, start = [], 0
    for block in layout.blocks:
        chunk = raw_mask[start : start + block.dim]
        if block.kind == "pose":
            parts.append(np.concatenate([chunk[:3], np.repeat(chunk[3:6].any(), 6)]))
        else:
            parts.append(chunk)
        start += block.dim
    return np.concatenate(parts).astype(bool)
