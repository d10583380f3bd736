"""Cheap OpenCV rendering helpers shared by the environments.

Everything expensive (backgrounds, tile sprites, high-resolution shape masks, noise textures) is
drawn once and cached; a step only copies and composes cached arrays.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import cv2
import numpy as np

SPRITE_RES = 128
"""Side of the high-resolution canvas procedural shape masks are drawn on."""


def cell_edges(n: int, size: int, margin: int = 0) -> np.ndarray:
    """Integer pixel edges of ``n`` equal cells spanning ``[margin, size - margin)``.

    Examples:
        >>> cell_edges(4, 64).tolist()
        [0, 16, 32, 48, 64]
    """
    return np.round(np.linspace(margin, size - margin, n + 1)).astype(np.int64)


@functools.lru_cache(maxsize=16)
def noise_bank(size: int, strength: float = 1.0, count: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """``count`` cached Gaussian noise textures (std ``16 * strength``), split in signs.

    Returns:
        ``(positive, negative)`` uint8 arrays of shape ``(count, size, size, 3)``: add the first
        and subtract the second (saturating OpenCV ops, much faster than int16 arithmetic).
    """
    rng = np.random.default_rng(12345)
    noise = np.round(rng.normal(0.0, 16.0 * strength, (count, size, size, 3)))
    positive = np.clip(noise, 0, 255).astype(np.uint8)
    negative = np.clip(-noise, 0, 255).astype(np.uint8)
    return positive, negative


def add_noise(image: np.ndarray, index: int, strength: float) -> np.ndarray:
    """Add cached noise texture ``index`` of std ``16 * strength`` to ``image`` (saturating)."""
    if strength <= 0:
        return image
    positive, negative = noise_bank(image.shape[0], float(strength))
    k = index % len(positive)
    out = cv2.add(image, positive[k])
    return cv2.subtract(out, negative[k], dst=out)


@functools.lru_cache(maxsize=512)
def lighting_background(size: int, base: int, direction: int, contrast: int) -> np.ndarray:
    """A cached grey background with a linear lighting gradient, read-only.

    Args:
        size: image side.
        base: mean brightness (0-255).
        direction: one of 8 gradient directions (multiples of 45 degrees).
        contrast: brightness difference across the image.
    """
    theta = direction * np.pi / 4.0
    ys, xs = np.mgrid[0:size, 0:size].astype(np.float32) / max(size - 1, 1) - 0.5
    ramp = xs * np.cos(theta) + ys * np.sin(theta)
    grey = np.clip(base + contrast * ramp, 0, 255).astype(np.uint8)
    image = np.repeat(grey[..., None], 3, axis=2)
    image.setflags(write=False)
    return image


def draw_progress(image: np.ndarray, done: int, total: int) -> None:
    """Draw an in-place progress bar along the bottom edge: ``done`` of ``total`` filled.

    The bar makes the number of remaining objects / rounds part of the observation, so that
    the state is fully observable and Q* is a function of the image.
    """
    size = image.shape[0]
    height = max(2, size // 32)
    image[size - height :, :] = (40, 40, 40)
    filled = int(round(size * done / total))
    if filled:
        image[size - height :, :filled] = (255, 210, 0)


class Look(NamedTuple):
    """Nuisance parameters of one procedural sprite sample (pose, size, lighting, noise)."""

    angle: float
    """Rotation in degrees."""
    scale: float
    """Sprite size relative to the image side."""
    dx: float
    """Horizontal shift as a fraction of the image side."""
    dy: float
    """Vertical shift as a fraction of the image side."""
    light: int
    """Lighting level in ``[0, 8)`` (darker to brighter)."""
    light_dir: int
    """Direction of the background lighting gradient in ``[0, 8)`` (45-degree steps)."""
    noise: int
    """Index of the cached noise texture."""
    mirror: bool
    """Mirror the sprite left-right."""


def sample_look(
    rng: np.random.Generator,
    *,
    max_angle: float = 180.0,
    scale: tuple[float, float] = (0.55, 0.85),
    max_shift: float = 0.08,
) -> Look:
    """Draw a :class:`Look` from ``rng``."""
    return Look(
        angle=float(rng.uniform(-max_angle, max_angle)),
        scale=float(rng.uniform(*scale)),
        dx=float(rng.uniform(-max_shift, max_shift)),
        dy=float(rng.uniform(-max_shift, max_shift)),
        light=int(rng.integers(8)),
        light_dir=int(rng.integers(8)),
        noise=int(rng.integers(32)),
        mirror=bool(rng.integers(2)),
    )


def premultiplied_sprite(
    mask: np.ndarray, color: tuple[int, int, int], outline: float = 0.45
) -> np.ndarray:
    """Colour a high-resolution mask into a read-only premultiplied RGBA sprite.

    Args:
        mask: ``(R, R)`` silhouette or ``(R, R, 2)`` silhouette + outline mask, uint8.
        color: RGB colour under neutral lighting.
        outline: brightness factor of the outline pixels.

    Returns:
        ``(R, R, 4)`` uint8, RGB premultiplied by alpha (so warping it with a black border and
        adding it over ``background * (1 - alpha)`` blends the edges correctly).
    """
    fill = mask if mask.ndim == 2 else mask[..., 0]
    rgb = np.broadcast_to(np.asarray(color, np.float32), (*fill.shape, 3)).copy()
    if mask.ndim == 3:
        rgb *= 1.0 - (1.0 - outline) * (mask[..., 1:2].astype(np.float32) / 255.0)
    rgb *= fill[..., None].astype(np.float32) / 255.0
    sprite = np.concatenate([np.round(rgb).astype(np.uint8), fill[..., None]], axis=2)
    sprite.setflags(write=False)
    return np.ascontiguousarray(sprite)


def render_sprite(sprite: np.ndarray, size: int, look: Look, noise: float = 0.6) -> np.ndarray:
    """Render a premultiplied RGBA sprite posed, lit and noisy into a ``(size, size, 3)`` image.

    One ``warpAffine`` of the cached sprite (rotation, scale, shift and mirror in one matrix),
    a lit background from the cache, two saturating blends and cached noise: ~30 us at 64x64.

    Args:
        sprite: ``(R, R, 4)`` output of :func:`premultiplied_sprite`.
        size: output side.
        look: pose, lighting and noise parameters.
        noise: noise strength (std ``16 * noise``; 0 disables it).
    """
    res = sprite.shape[0]
    matrix = cv2.getRotationMatrix2D((res / 2.0, res / 2.0), look.angle, look.scale * size / res)
    if look.mirror:  # x -> res - 1 - x before rotating
        matrix[:, 2] += matrix[:, 0] * (res - 1)
        matrix[:, 0] = -matrix[:, 0]
    matrix[0, 2] += size * (0.5 + look.dx) - res / 2.0
    matrix[1, 2] += size * (0.5 + look.dy) - res / 2.0
    warped = cv2.warpAffine(sprite, matrix, (size, size), flags=cv2.INTER_LINEAR, borderValue=0)
    rgb = cv2.cvtColor(warped, cv2.COLOR_RGBA2RGB)
    alpha = cv2.cvtColor(np.ascontiguousarray(warped[..., 3]), cv2.COLOR_GRAY2RGB)
    background = lighting_background(size, 95 + 14 * look.light, look.light_dir, 70)
    image = cv2.multiply(background, cv2.bitwise_not(alpha), scale=1.0 / 255.0)
    shade = 0.72 + 0.05 * look.light
    image = cv2.add(image, cv2.convertScaleAbs(rgb, alpha=shade))
    return add_noise(image, look.noise, noise)
