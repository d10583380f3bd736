"""Write the environment gallery: a PNG grid of observations and one oracle-episode GIF per env.

Outputs ``envs/assets/gallery.png`` and ``envs/assets/<name>_oracle.gif`` (shown in
``envs/README.md``). Needs the ``plots`` extra for imageio.

Usage::

    .venv/bin/python recipes/gallery.py
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import cv2
import gymnasium as gym
import numpy as np

import envs  # noqa: F401  (registers the environments)

ROWS: list[tuple[str, str, list[dict[str, Any]]]] = [
    (
        "TargetReach",
        "torchrl_elm/TargetReach-v0",
        [{}] * 4 + [{"links": 3}] * 4,
    ),
    (
        "Maze",
        "torchrl_elm/Maze-v0",
        [{"size": 5}, {"size": 7}, {"size": 7, "random_goal": True}, {"size": 9}]
        + [{"size": 11, "new_maze_each_episode": True}] * 2
        + [{"size": 15, "new_maze_each_episode": True}] * 2,
    ),
    (
        "SlidePuzzle",
        "torchrl_elm/SlidePuzzle-v0",
        [{"rows": 2, "cols": 2}, {"rows": 2, "cols": 3}]
        + [{"scramble_depth": d} for d in (2, 10, 40)]
        + [{"rows": 4, "cols": 4, "scramble_depth": d} for d in (4, 10, 16)],
    ),
    (
        "ObjectSorting",
        "torchrl_elm/ObjectSorting-v0",
        [{"n_classes": 6}] * 4 + [{"n_classes": 6, "sort_by": "color"}] * 4,
    ),
    ("RockPaperScissors", "torchrl_elm/RockPaperScissors-v0", [{}] * 8),
]
"""Gallery rows: label, env id, one kwargs dict per column."""

SCALE = 2
"""Upscaling of the 64x64 observations in the PNG grid."""


def gallery(path: Path) -> None:
    """Write a grid with one row of sample observations per environment."""
    label_width, tile = 200, 64 * SCALE
    rows = []
    for label, env_id, variants in ROWS:
        images = []
        for column, kwargs in enumerate(variants):
            env = gym.make(env_id, **kwargs)
            obs, _ = env.reset(seed=column)
            images.append(cv2.resize(obs, (tile, tile), interpolation=cv2.INTER_NEAREST))
        row = np.hstack([np.full((tile, label_width, 3), 255, np.uint8), *images])
        cv2.putText(row, label, (8, tile // 2 + 6), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 1)
        rows.append(row)
    grid = np.vstack(rows)
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), cv2.cvtColor(grid, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, 9])


def oracle_gif(
    env_id: str, path: Path, seed: int = 0, render_size: int = 128, **kwargs: Any
) -> int:
    """Save an oracle episode of ``env_id`` as a looping GIF; return its number of frames."""
    try:
        import imageio.v2 as imageio
    except ImportError as error:  # pragma: no cover - depends on the installed extras
        raise ImportError(
            "recipes/gallery.py needs imageio: pip install 'torchrl_elm[plots]'"
        ) from error
    env = gym.make(env_id, render_mode="rgb_array", render_size=render_size, **kwargs)
    env.reset(seed=seed)
    if hasattr(env.unwrapped, "goal_distance"):  # show a long episode: farthest of 30 starts
        seed = max(range(30), key=lambda s: (env.reset(seed=s), env.unwrapped.goal_distance())[1])
        env.reset(seed=seed)
    frames = [env.render()]
    while True:
        _, _, terminated, truncated, _ = env.step(env.unwrapped.optimal_actions()[0])
        frames.append(env.render())
        if terminated or truncated:
            break
    frames += [frames[-1]] * 4  # linger on the final frame
    imageio.mimsave(path, frames, duration=0.2, loop=0)
    return len(frames)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("envs/assets"))
    args = parser.parse_args()
    gallery(args.out / "gallery.png")
    gifs = {
        "target_reach": ("torchrl_elm/TargetReach-v0", {"links": 3}),
        "maze": ("torchrl_elm/Maze-v0", {"size": 7, "image_size": 96}),
        "slide_puzzle": ("torchrl_elm/SlidePuzzle-v0", {"scramble_depth": 12}),
        "object_sorting": ("torchrl_elm/ObjectSorting-v0", {"objects_per_episode": 8}),
        "rock_paper_scissors": ("torchrl_elm/RockPaperScissors-v0", {"rounds": 8}),
    }
    for name, (env_id, kwargs) in gifs.items():
        path = args.out / f"{name}_oracle.gif"
        oracle_gif(env_id, path, **kwargs)
        print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KB)")
    print(f"wrote {args.out / 'gallery.png'}")


if __name__ == "__main__":
    main()
