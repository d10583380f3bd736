"""recipes/greedy_failures.py: where a greedy policy's failed episodes got to, and the cycle they ended in."""

from __future__ import annotations

import itertools

import gymnasium
import pytest

import envs  # noqa: F401
from tests.scripts import load_recipe_script
from torchrl_elm.agent import Agent

script = load_recipe_script("greedy_failures")


class Scripted:
    """A stand-in for a trained agent: plays a fixed sequence of actions, whatever it sees."""

    def __init__(self, *actions: int) -> None:
        self._actions = itertools.cycle(actions)

    def predict(self, obs):
        return next(self._actions), None


def test_a_policy_pushing_one_way_ends_stuck_and_one_stepping_back_and_forth_ends_in_a_2_cycle():
    env = gymnasium.make("torchrl_elm/Maze-v0")
    up = [script.episode(Scripted(0), env, seed) for seed in range(6)]
    failed = [r for r in up if not r["success"]]
    assert failed and all(r["end_cycle_period"] == 1 for r in failed)  # walked into a wall and stayed
    assert all(r["closest_steps"] <= min(r["start_steps"], r["end_steps"]) for r in up)
    back_and_forth = [script.episode(Scripted(0, 1), env, seed) for seed in range(6)]
    periods = {r["end_cycle_period"] for r in back_and_forth if not r["success"]}
    assert 2 in periods and periods <= {1, 2}


def test_failures_of_a_trained_run_are_summarised_and_tasks_without_goal_distances_refused(tmp_path):
    Agent("maze_elm", frames=1600, init_random_frames=800, encoder_fit_frames=800, frames_per_batch=400, out=tmp_path / "maze", progress=False).learn().close()
    report = script.failures(tmp_path / "maze", episodes=4)
    s = report["summary"]
    assert s["episodes"] == 4 and s["failed"] == len(report["failures"]) <= 4
    assert s["ended_stuck"] + s["ended_cycling"] <= s["failed"] and s["came_within_2_steps"] <= s["failed"]
    assert all(not r["success"] for r in report["failures"])
    with pytest.raises(ValueError, match="episodes must be at least 1, got 0"):
        script.failures(tmp_path / "maze", episodes=0)
    Agent("cartpole_elm", frames=600, out=tmp_path / "cartpole", progress=False).learn().close()
    with pytest.raises(ValueError, match="'CartPole-v1' has no goal_distance"):
        script.failures(tmp_path / "cartpole", episodes=1)
