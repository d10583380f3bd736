"""The five thesis tasks as Gymnasium environments (see envs/README.md).

Importing this package registers ``torchrl_elm/TargetReach-v0``, ``torchrl_elm/Maze-v0``,
``torchrl_elm/SlidePuzzle-v0``, ``torchrl_elm/ObjectSorting-v0`` and
``torchrl_elm/RockPaperScissors-v0``. ``gymnasium.make("envs:torchrl_elm/Maze-v0")`` imports it
for you.

Examples:
    >>> import gymnasium
    >>> env = gymnasium.make("envs:torchrl_elm/Maze-v0", size=9)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, obs.dtype.name, bool(info["is_success"])
    ((64, 64, 3), 'uint8', False)
    >>> env.unwrapped.q_star(0.95).shape  # exact oracle, through the wrapper stack
    (4,)
"""

from __future__ import annotations

import gymnasium

from envs.maze import MazeEnv
from envs.object_sorting import ObjectSortingEnv
from envs.rock_paper_scissors import RockPaperScissorsEnv
from envs.slide_puzzle import SlidePuzzleEnv
from envs.target_reach import TargetReachEnv

__all__ = [
    "ENV_IDS",
    "MazeEnv",
    "ObjectSortingEnv",
    "RockPaperScissorsEnv",
    "SlidePuzzleEnv",
    "TargetReachEnv",
]

_REGISTRATIONS = {
    # id: (entry point, max_episode_steps, reward_threshold on the undiscounted episode return)
    "torchrl_elm/TargetReach-v0": ("envs.target_reach:TargetReachEnv", 100, 0.9),
    "torchrl_elm/Maze-v0": ("envs.maze:MazeEnv", 200, 0.9),
    "torchrl_elm/SlidePuzzle-v0": ("envs.slide_puzzle:SlidePuzzleEnv", 100, 0.9),
    "torchrl_elm/ObjectSorting-v0": ("envs.object_sorting:ObjectSortingEnv", 100, 8.0),
    "torchrl_elm/RockPaperScissors-v0": (
        "envs.rock_paper_scissors:RockPaperScissorsEnv",
        100,
        9.0,
    ),
}

ENV_IDS: tuple[str, ...] = tuple(_REGISTRATIONS)
"""The registered environment ids."""

for _env_id, (_entry_point, _max_steps, _threshold) in _REGISTRATIONS.items():
    if _env_id not in gymnasium.registry:
        gymnasium.register(
            id=_env_id,
            entry_point=_entry_point,
            max_episode_steps=_max_steps,
            reward_threshold=_threshold,
        )
