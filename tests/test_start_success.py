"""recipes/start_success.py: greedy success over every start of the scored env, weighed by how often it comes up."""

from __future__ import annotations

import gymnasium
import pytest

import envs  # noqa: F401
from tests.scripts import load_recipe_script
from torchrl_elm.agent import Agent

script = load_recipe_script("start_success")
failures = load_recipe_script("greedy_failures")


@pytest.fixture(scope="module")
def maze_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "maze"
    Agent("maze_elm", frames=1600, init_random_frames=800, encoder_fit_frames=800, frames_per_batch=400, out=out,
          progress=False).learn().close()
    return out


def test_batched_rollouts_agree_with_one_episode_at_a_time(maze_run):
    agent = Agent.load(maze_run)
    env = gymnasium.make(agent.config.env, **agent.config.env_kwargs_for(evaluation=True))
    starts = []
    for seed in range(8):
        env.reset(seed=seed)
        starts.append(env.unwrapped.get_state())
    batched = script.greedy_outcomes(agent, env, starts)
    one_by_one = [failures.episode(agent, env, seed)["success"] for seed in range(8)]
    assert batched.tolist() == one_by_one


def test_the_report_weighs_each_start_by_its_draws(maze_run):
    report = script.start_success(maze_run, resets=40)
    assert 1 <= report["start_states"] <= 40 and 0 <= report["start_states_failed"] <= report["start_states"]
    assert 0.0 <= report["expected_success"] <= 1.0
    assert (report["expected_success"] == 1.0) == (report["start_states_failed"] == 0)
    agent = Agent.load(maze_run)
    env = gymnasium.make(agent.config.env, **agent.config.env_kwargs_for(evaluation=True))
    draws = script.start_distribution(env, 40)
    outcome = dict(zip(draws, script.greedy_outcomes(agent, env, list(draws)), strict=True))
    assert report["expected_success"] == pytest.approx(sum(n * outcome[s] for s, n in draws.items()) / 40, abs=1e-4)


def test_bad_input_is_refused_naming_it(maze_run, tmp_path):
    with pytest.raises(ValueError, match="resets must be at least 1, got 0"):
        script.start_success(maze_run, resets=0)
    Agent("cartpole_elm", frames=600, out=tmp_path / "cartpole", progress=False).learn().close()
    with pytest.raises(ValueError, match="'CartPole-v1' has no goal_distance"):
        script.start_success(tmp_path / "cartpole", resets=2)
