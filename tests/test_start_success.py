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


def test_the_report_gives_the_chance_that_the_runs_own_final_evaluation_passes(maze_run):
    report = script.start_success(maze_run, resets=40)
    assert report["threshold"] == 0.9 and report["eval_episodes"] == Agent.load(maze_run).config.eval_episodes
    expected = script.gate_pass_probability(report["expected_success"], report["eval_episodes"], 0.9)
    assert report["gate_pass_probability"] == round(expected, 4)


@pytest.mark.parametrize(("p", "episodes", "threshold", "want"), [
    (1.0, 20, 0.9, 1.0), (0.0, 20, 0.9, 0.0), (0.5, 2, 0.5, 0.75), (0.9, 20, 0.9, 0.9**20 + 20 * 0.9**19 * 0.1
                                                                     + 190 * 0.9**18 * 0.01)])
def test_gate_pass_probability_is_the_binomial_tail_at_the_threshold(p, episodes, threshold, want):
    assert script.gate_pass_probability(p, episodes, threshold) == pytest.approx(want)


def test_gate_pass_probability_refuses_what_is_not_a_probability():
    with pytest.raises(ValueError, match="expected_success must be in"):
        script.gate_pass_probability(1.2, 20, 0.9)
