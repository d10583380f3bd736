"""Bad arguments and actions raise clear ValueError / TypeError."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import load_env_creator

from tests.envs.helpers import ENV_IDS, make

BAD_KWARGS = [
    ("torchrl_elm/Maze-v0", {"size": 4}, ValueError, "size must be in"),
    ("torchrl_elm/Maze-v0", {"size": 16}, ValueError, "size must be in"),
    ("torchrl_elm/Maze-v0", {"size": 7.0}, TypeError, "size must be an int"),
    (
        "torchrl_elm/Maze-v0",
        {"maze_seed": 1, "new_maze_each_episode": True},
        ValueError,
        "maze_seed",
    ),
    ("torchrl_elm/SlidePuzzle-v0", {"rows": 1}, ValueError, "rows must be in"),
    ("torchrl_elm/SlidePuzzle-v0", {"cols": 5}, ValueError, "cols must be in"),
    ("torchrl_elm/SlidePuzzle-v0", {"scramble_depth": 0}, ValueError, "scramble_depth"),
    ("torchrl_elm/SlidePuzzle-v0", {"scramble_depth": 201}, ValueError, "scramble_depth"),
    ("torchrl_elm/SlidePuzzle-v0", {"rows": 4, "cols": 4, "scramble_depth": 17}, ValueError, "16"),
    ("torchrl_elm/SlidePuzzle-v0", {"min_scramble_depth": 0}, ValueError, "min_scramble_depth"),
    ("torchrl_elm/SlidePuzzle-v0", {"scramble_depth": 6, "min_scramble_depth": 7}, ValueError,
     "min_scramble_depth must be in \\[1, 6\\]"),
    ("torchrl_elm/SlidePuzzle-v0", {"full_depth_probability": 1.5}, ValueError,
     "full_depth_probability must be in \\[0.0, 1.0\\], got 1.5"),
    ("torchrl_elm/TargetReach-v0", {"links": 4}, ValueError, "links must be one of"),
    ("torchrl_elm/TargetReach-v0", {"joint_steps": 4}, ValueError, "joint_steps"),
    ("torchrl_elm/TargetReach-v0", {"success_radius": 0.0}, ValueError, "success_radius"),
    ("torchrl_elm/TargetReach-v0", {"joint_steps": 8, "num_targets": 65}, ValueError, "num_targets must be in \\[1, 64\\]"),
    ("torchrl_elm/TargetReach-v0", {"num_targets": 2.5}, TypeError, "num_targets must be an int"),
    ("torchrl_elm/ObjectSorting-v0", {"sort_by": "size"}, ValueError, "sort_by"),
    ("torchrl_elm/ObjectSorting-v0", {"n_classes": 7}, ValueError, "n_classes"),
    ("torchrl_elm/ObjectSorting-v0", {"objects_per_episode": 0}, ValueError, "objects_per_episode"),
    ("torchrl_elm/RockPaperScissors-v0", {"opponent": "smart"}, ValueError, "opponent"),
    ("torchrl_elm/RockPaperScissors-v0", {"reveal": "next"}, ValueError, "reveal"),
    ("torchrl_elm/RockPaperScissors-v0", {"probs": (0.5, 0.5, 0.5)}, ValueError, "sum"),
    ("torchrl_elm/RockPaperScissors-v0", {"pattern": (0, 3)}, ValueError, "pattern"),
    ("torchrl_elm/RockPaperScissors-v0", {"pattern": ()}, ValueError, "pattern"),
    ("torchrl_elm/RockPaperScissors-v0", {"rounds": 0}, ValueError, "rounds"),
]


@pytest.mark.parametrize(("env_id", "kwargs", "error", "match"), BAD_KWARGS)
def test_bad_arguments(env_id, kwargs, error, match):
    with pytest.raises(error, match=match):
        make(env_id, **kwargs)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"image_size": 15}, ValueError),
        ({"image_size": 513}, ValueError),
        ({"image_size": 64.0}, TypeError),
        ({"render_size": 8}, ValueError),
        ({"render_mode": "human"}, ValueError),
    ],
)
def test_bad_image_arguments(env_id, kwargs, error):
    env_class = load_env_creator(gym.spec(env_id).entry_point)  # gym.make wraps "human" itself
    with pytest.raises(error):
        env_class(**kwargs)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_bad_actions(env_id):
    env = make(env_id).unwrapped
    env.reset(seed=0)
    n = env.action_space.n
    with pytest.raises(ValueError, match=rf"action must be in \[0, {n}\), got {n}"):
        env.step(n)
    with pytest.raises(ValueError, match="got -1"):
        env.step(-1)
    for bad in (1.0, "1", True, None, np.array([0, 1]), np.array(0.5)):
        with pytest.raises(TypeError, match="action must be"):
            env.step(bad)
    env.step(np.int64(0))  # NumPy integers and 0-d integer arrays are fine
    env.step(np.array(0))


def test_step_before_reset_and_bad_gamma():
    env = make("torchrl_elm/Maze-v0").unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    with pytest.raises(RuntimeError, match="reset"):
        env.q_star(0.9)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="gamma"):
        env.q_star(1.5)
    with pytest.raises(ValueError, match="gamma"):
        env.sample_eval_set(2, seed=0, gamma=-0.1)
    with pytest.raises(TypeError, match="MazeState"):
        env.set_state((0, (0, 0), (4, 4)))
