"""Writes an episode's frames as a GIF (or MP4 with imageio-ffmpeg), upscaled for viewing."""

from __future__ import annotations

from pathlib import Path

import numpy as np

VIDEO_SUFFIXES = (".gif", ".mp4")


def write_video(path: str | Path, frames: list[np.ndarray], *, fps: int = 8, min_size: int = 128) -> Path:
    """Saves ``(H, W, 3)`` uint8 frames to ``path`` (``.gif`` or ``.mp4``), nearest-upscaled.

    Raises:
        ValueError: for an unknown extension or no frames.
        ImportError: naming the extra to install when imageio (or its ffmpeg plugin) is missing.
    """
    path = Path(path)
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise ValueError(f"video file must end in .gif or .mp4, got {str(path)!r}")
    if not frames:
        raise ValueError("no frames to write")
    try:
        import imageio.v3 as iio
    except ImportError as err:
        raise ImportError("writing videos needs imageio: pip install 'torchrl_elm[plots]'") from err
    scale = max(1, int(np.ceil(min_size / max(frames[0].shape[:2]))))
    video = np.stack([f.repeat(scale, 0).repeat(scale, 1) for f in frames])
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".gif":
        iio.imwrite(path, video, duration=1000 / fps, loop=0)
    else:
        try:
            iio.imwrite(path, video, fps=fps, plugin="pyav")
        except (ImportError, ValueError) as err:
            raise ImportError("writing .mp4 needs PyAV: pip install av (or write a .gif)") from err
    return path
