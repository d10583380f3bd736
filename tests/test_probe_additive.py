"""recipes/probe_additive.py: the best sum over objects fits Q* where it is one, and not where it is not."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import pytest

import envs  # noqa: F401  (registers the project's env ids)
from tests.scripts import load_recipe_script
from torchrl_elm.config import load_config

ROOT = Path(__file__).resolve().parents[1]
RECIPES = ROOT / "torchrl_elm" / "recipes"


def test_one_hot_objects_marks_each_object_state_once():
    module = load_recipe_script("probe_additive")
    reach = gymnasium.make("torchrl_elm/TargetReach-v0").unwrapped
    x = module.one_hot_objects(reach, reach.evaluation_states(5, seed=0))
    assert x.shape == (5, 2 * 24**2) and x.sum(1).tolist() == [2.0] * 5
    assert x[:, : 24**2].sum(1).tolist() == [1.0] * 5  # one arm configuration, then one target
    puzzle = gymnasium.make("torchrl_elm/SlidePuzzle-v0").unwrapped
    assert module.one_hot_objects(puzzle, puzzle.evaluation_states(4, seed=0)).shape == (4, 81)


def test_one_hot_objects_refuses_an_env_whose_objects_it_does_not_know():
    module = load_recipe_script("probe_additive")
    maze = gymnasium.make("torchrl_elm/Maze-v0").unwrapped
    with pytest.raises(ValueError, match=r"probe_additive knows the objects of \['SlidePuzzleEnv', 'TargetReachEnv'\], "
                                         r"got MazeEnv"):
        module.one_hot_objects(maze, maze.evaluation_states(2, seed=0))


def test_a_fixed_target_is_a_sum_over_objects_and_any_target_is_not():
    probe = load_recipe_script("probe_additive").probe
    any_target = load_config(RECIPES / "target_reach_any_kpelm.yaml")
    fixed = load_config(RECIPES / "target_reach_any_kpelm.yaml", overrides=["env_kwargs={num_targets: 1, joint_steps: 8}"])
    exact = probe(fixed, train_states=3000, test_states=300, seed=0)  # Q* is a function of the arm alone
    assert exact["test_optimal_action_rate"] > 0.95, exact
    assert set(exact["test_optimal_action_rate_by_steps_to_goal"]) >= {"1", "2"}
    summed = probe(any_target, train_states=3000, test_states=300, seed=0)
    assert summed["test_optimal_action_rate"] < 0.6, summed
    assert abs(summed["test_optimal_action_rate"] - summed["test_uniform_action_rate"]) < 0.1, summed  # chance
