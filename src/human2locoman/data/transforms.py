"""Image transforms of the training pipeline: resize, ImageNet normalisation, colour jitter, random crop and shift.

Frames are ``(H, W, 3)`` uint8 RGB until :func:`normalize_image` turns them into the model's
``(3, H, W)`` float32 input. Augmentations draw their parameters from a caller-supplied
``numpy.random.Generator`` so that the caller decides what the randomness derives from.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from human2locoman.errors import ConfigError

IMAGENET_MEAN = np.array([0.485, 0.456, 0.406], dtype=np.float32)
IMAGENET_STD = np.array([0.229, 0.224, 0.225], dtype=np.float32)
_SCALE = (1.0 / (255.0 * IMAGENET_STD)).astype(np.float32)
_SHIFT = (IMAGENET_MEAN / IMAGENET_STD).astype(np.float32)
_LOOKUP = np.arange(256, dtype=np.float32)[None, :] * _SCALE[:, None] - _SHIFT[:, None]
"""``(3, 256)``: the normalised value of each uint8 level per channel."""
_LUMA = np.array([0.299, 0.587, 0.114], dtype=np.float32)


def resize(frame: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """``(H0, W0, 3)`` uint8 -> ``(H, W, 3)`` uint8 for ``size = (H, W)`` (area filter when shrinking)."""
    height, width = size
    if frame.shape[:2] == (height, width):
        return frame
    shrinking = height <= frame.shape[0] and width <= frame.shape[1]
    interpolation = cv2.INTER_AREA if shrinking else cv2.INTER_LINEAR
    return np.asarray(cv2.resize(frame, (width, height), interpolation=interpolation))


def normalize_image(frame: np.ndarray) -> np.ndarray:
    """``(H, W, 3)`` RGB in 0..255 (uint8 or float) -> ``(3, H, W)`` float32, ``(x / 255 - mean) / std``.

    uint8 frames go through a per-channel lookup table (exact, and a few times faster than arithmetic).
    """
    chw = frame.transpose(2, 0, 1)
    if frame.dtype == np.uint8:
        out = np.empty(chw.shape, dtype=np.float32)
        for channel in range(3):
            np.take(_LOOKUP[channel], chw[channel], out=out[channel])
        return out
    return np.ascontiguousarray(chw.astype(np.float32) * _SCALE[:, None, None] - _SHIFT[:, None, None])


@dataclass(frozen=True)
class Augmentation:
    """Training-time image augmentation.

    ``color_jitter`` s: brightness, contrast and saturation each scaled by a factor drawn from
    ``U[1 - s, 1 + s]`` (0 = off). ``random_crop`` r: a random window of ``r`` times the height and
    width, resized back to the frame size (None = off). ``random_shift`` p: the frame padded by ``p``
    pixels (edges repeated) and cut back to its size at a random offset, i.e. shifted by up to ``p``
    pixels each way (DrQ's augmentation; 0 = off).
    """

    color_jitter: float = 0.0
    random_crop: float | None = None
    random_shift: int = 0

    def __post_init__(self) -> None:
        if not 0.0 <= self.color_jitter < 1.0:
            raise ConfigError(f"color_jitter must be in [0, 1), got {self.color_jitter}")
        if self.random_crop is not None and not 0.0 < self.random_crop < 1.0:
            raise ConfigError(f"random_crop must be a ratio in (0, 1) or null, got {self.random_crop}")
        if not isinstance(self.random_shift, int) or isinstance(self.random_shift, bool) or self.random_shift < 0:
            raise ConfigError(f"random_shift must be a non-negative number of pixels, got {self.random_shift!r}")

    @property
    def enabled(self) -> bool:
        return self.color_jitter > 0.0 or self.random_crop is not None or self.random_shift > 0

    def __call__(self, frame: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """``(H, W, 3)`` uint8 -> ``(H, W, 3)`` float32 in 0..255, same size."""
        if self.random_crop is not None:
            frame = _random_crop(frame, self.random_crop, rng)
        if self.random_shift > 0:
            frame = _random_shift(frame, self.random_shift, rng)
        image = frame.astype(np.float32)
        if self.color_jitter > 0.0:
            image = _color_jitter(image, self.color_jitter, rng)
        return image


def _random_crop(frame: np.ndarray, ratio: float, rng: np.random.Generator) -> np.ndarray:
    height, width = frame.shape[:2]
    crop_h, crop_w = max(1, round(ratio * height)), max(1, round(ratio * width))
    top = int(rng.integers(0, height - crop_h + 1))
    left = int(rng.integers(0, width - crop_w + 1))
    window = np.ascontiguousarray(frame[top : top + crop_h, left : left + crop_w])
    return np.asarray(cv2.resize(window, (width, height), interpolation=cv2.INTER_LINEAR))


def _random_shift(frame: np.ndarray, pad: int, rng: np.random.Generator) -> np.ndarray:
    height, width = frame.shape[:2]
    padded = np.pad(frame, ((pad, pad), (pad, pad), (0, 0)), mode="edge")
    top, left = (int(v) for v in rng.integers(0, 2 * pad + 1, size=2))
    return padded[top : top + height, left : left + width]


def _color_jitter(image: np.ndarray, strength: float, rng: np.random.Generator) -> np.ndarray:
    brightness, contrast, saturation = rng.uniform(1.0 - strength, 1.0 + strength, size=3)
    image = image * np.float32(brightness)
    gray = image @ _LUMA
    image = (image - gray.mean()) * np.float32(contrast) + gray.mean()
    gray = (image @ _LUMA)[..., None]
    image = (image - gray) * np.float32(saturation) + gray
    return np.clip(image, 0.0, 255.0, out=image)
