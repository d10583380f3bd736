"""Load a class-per-subfolder photo dataset (``root/<class>/*.png``) for the visual tasks."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".webp", ".tif", ".tiff")
"""File suffixes (case-insensitive) read as images; other files are ignored."""


def load_image_folder(
    root: str | Path, image_size: int, classes: Sequence[str] | None = None
) -> tuple[tuple[str, ...], tuple[np.ndarray, ...]]:
    """Read every image of ``root/<class>/`` with OpenCV, as RGB resized to ``image_size``.

    Args:
        root: dataset folder with one subfolder per class.
        image_size: side of the square output images (area interpolation).
        classes: required class folder names, in label order (e.g.
            ``("rock", "paper", "scissors")``). ``None``: every subfolder, sorted by name
            (at least two are required).

    Returns:
        ``(class_names, images)`` with ``images[k]`` a read-only ``(n_k, S, S, 3)`` uint8 array.

    Raises:
        ValueError: the folder is missing, a class folder is missing or holds no image, or an
            image file cannot be decoded; the message names the path and what was expected.

    Examples:
        >>> names, images = load_image_folder("rps", 64, ("rock", "paper", "scissors"))  # doctest: +SKIP
        >>> images[0].shape  # doctest: +SKIP
        (120, 64, 64, 3)
    """
    return _load(str(root), int(image_size), None if classes is None else tuple(classes))


@functools.lru_cache(maxsize=8)
def _load(
    root: str, image_size: int, classes: tuple[str, ...] | None
) -> tuple[tuple[str, ...], tuple[np.ndarray, ...]]:
    path = Path(root)
    if not path.is_dir():
        raise ValueError(
            f"image_dir {str(path)!r} is not a directory; expected a folder with one "
            "subfolder of images per class"
        )
    if classes is None:
        classes = tuple(sorted(p.name for p in path.iterdir() if p.is_dir()))
        if len(classes) < 2:
            raise ValueError(
                f"image_dir {str(path)!r} has {len(classes)} class subfolder(s) {list(classes)}; "
                "expected at least 2 (one subfolder of images per class)"
            )
    else:
        missing = [name for name in classes if not (path / name).is_dir()]
        if missing:
            raise ValueError(
                f"image_dir {str(path)!r} lacks the class folder(s) {missing}; expected "
                f"subfolders {list(classes)}"
            )
    images = []
    for name in classes:
        files = sorted(
            f for f in (path / name).iterdir() if f.is_file() and f.suffix.lower() in IMAGE_SUFFIXES
        )
        if not files:
            raise ValueError(
                f"class folder {str(path / name)!r} holds no image; expected files ending in "
                f"{', '.join(IMAGE_SUFFIXES)}"
            )
        stack = np.stack([_read(f, image_size) for f in files])
        stack.setflags(write=False)
        images.append(stack)
    return classes, tuple(images)


def _read(file: Path, image_size: int) -> np.ndarray:
    bgr = cv2.imread(str(file), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"cannot read image file {str(file)!r}: OpenCV could not decode it")
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    return cv2.resize(rgb, (image_size, image_size), interpolation=cv2.INTER_AREA)
