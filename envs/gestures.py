"""Procedural hand-gesture sprites (rock, paper, scissors) drawn once with OpenCV.

Each gesture is a high-resolution two-channel mask: channel 0 is the hand's silhouette,
channel 1 the dark outlines that separate fingers, palm and thumb. The environment warps the
cached mask (rotation, scale, shift, mirror) and colours it with a skin tone per sample.
"""

from __future__ import annotations

import functools

import cv2
import numpy as np

from envs.rendering import SPRITE_RES

GESTURES = ("rock", "paper", "scissors")
"""Gesture names in action / label order."""

SKIN_TONES = (
    (255, 219, 172),
    (241, 194, 125),
    (224, 172, 105),
    (198, 134, 66),
    (141, 85, 36),
    (92, 56, 30),
)
"""RGB skin tones the procedural hands are drawn with."""

_FINGER = 15  # finger thickness on the 128-pixel canvas


def _palm(canvas: np.ndarray) -> None:
    cv2.ellipse(canvas, (64, 86), (29, 27), 0, 0, 360, 255, -1, cv2.LINE_AA)


def _finger(canvas: np.ndarray, base: tuple[int, int], tip: tuple[int, int]) -> None:
    cv2.line(canvas, base, tip, 255, _FINGER, cv2.LINE_AA)


def _knuckle(canvas: np.ndarray, center: tuple[int, int]) -> None:
    cv2.circle(canvas, center, 10, 255, -1, cv2.LINE_AA)


def _parts(name: str) -> list[np.ndarray]:
    """The gesture as single-part masks in drawing order (back to front)."""
    parts = []

    def part(draw, *args) -> None:
        canvas = np.zeros((SPRITE_RES, SPRITE_RES), np.uint8)
        draw(canvas, *args)
        parts.append(canvas)

    if name == "rock":
        for x in (40, 57, 74, 90):
            part(_knuckle, (x, 62 + abs(x - 64) // 6))
        part(_palm)
        part(_finger, (38, 96), (78, 78))  # thumb folded across the fingers
    elif name == "paper":
        part(_finger, (48, 70), (40, 18))
        part(_finger, (62, 70), (62, 10))
        part(_finger, (76, 70), (84, 16))
        part(_finger, (86, 76), (104, 34))
        part(_palm)
        part(_finger, (44, 94), (12, 62))  # thumb
    elif name == "scissors":
        part(_finger, (54, 70), (34, 12))
        part(_finger, (70, 70), (92, 14))
        part(_knuckle, (84, 64))
        part(_knuckle, (95, 74))
        part(_palm)
        part(_finger, (38, 96), (76, 80))  # thumb folded
    else:
        raise ValueError(f"gesture must be one of {GESTURES}, got {name!r}")
    return parts


@functools.lru_cache(maxsize=4)
def gesture_mask(name: str) -> np.ndarray:
    """Cached ``(128, 128, 2)`` uint8 mask of gesture ``name``: silhouette and outlines.

    Examples:
        >>> gesture_mask("rock").shape
        (128, 128, 2)
    """
    parts = _parts(name)
    fill = np.max(parts, axis=0)
    lines = np.zeros_like(fill)
    for part in parts:  # back to front: a part hides the outlines of the parts behind it
        lines[part > 127] = 0
        contours, _ = cv2.findContours(
            (part > 127).astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE
        )
        cv2.drawContours(lines, contours, -1, 255, 3, cv2.LINE_AA)
    mask = np.ascontiguousarray(np.stack([fill, lines], axis=2))
    mask.setflags(write=False)
    return mask
