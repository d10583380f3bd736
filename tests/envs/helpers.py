"""Helpers shared by the environment tests."""

from __future__ import annotations

from pathlib import Path

import cv2
import gymnasium as gym
import numpy as np

import envs

ENV_IDS = envs.ENV_IDS


def make(env_id: str, **kwargs):
    """``gymnasium.make`` with the registration's wrappers."""
    return gym.make(env_id, **kwargs)


def write_image_folder(root: Path, classes: tuple[str, ...], per_class: int = 3) -> Path:
    """Write ``per_class`` random 40x30 PNGs into ``root/<class>/`` (a flat colour per class)."""
    rng = np.random.default_rng(0)
    for k, name in enumerate(classes):
        folder = root / name
        folder.mkdir(parents=True)
        for i in range(per_class):
            image = np.full((30, 40, 3), 40 * (k + 1), np.uint8)
            image += rng.integers(0, 30, image.shape, dtype=np.uint8)
            cv2.imwrite(str(folder / f"img{i}.png"), image)
        (folder / "notes.txt").write_text("ignored: not an image suffix")
    return root
