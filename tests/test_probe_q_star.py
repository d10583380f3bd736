"""recipes/probe_q_star.py: the exact-Q* least-squares probe separates easy from hard tasks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from tests.scripts import load_recipe_script
from torchrl_elm.config import load_config

ROOT = Path(__file__).resolve().parents[1]


def test_probe_scores_a_fixed_maze_near_perfect_and_random_targets_far_lower():
    probe = load_recipe_script("probe_q_star").probe
    maze = load_config(ROOT / "torchrl_elm" / "recipes" / "maze_elm.yaml", overrides=["model_kwargs.num_features=256"])
    row = probe(maze, train_states=600, test_states=200, seed=0)
    assert row["features"] == 256 and row["train_states"] == 600
    assert row["test_optimal_action_rate"] > 0.9  # 49 cells, every one sampled: fits Q* almost exactly
    by_steps = row["test_optimal_action_rate_by_steps_to_goal"]
    assert sum(b["states"] for b in by_steps.values()) == 200 and len(by_steps) >= 3
    assert all(b["rate"] > 0.8 for b in by_steps.values()), by_steps
    assert row["test_states_unseen"] == 0 and row["test_optimal_action_rate_unseen"] is None  # all fitted
    few = probe(maze, train_states=8, test_states=200, seed=0)
    assert 0 < few["test_states_unseen"] <= 200 and 0.0 <= few["test_optimal_action_rate_unseen"] <= 1.0
    reach = load_config(ROOT / "torchrl_elm" / "recipes" / "target_reach_helm.yaml",
                        overrides=["env_kwargs.num_targets=null", "model_kwargs.hidden_sizes=[64]",
                                   "model_kwargs.num_features=256"])
    hard = probe(reach, train_states=600, test_states=200, seed=0)
    assert hard["test_optimal_action_rate"] < row["test_optimal_action_rate"] - 0.2


def test_unseen_in_marks_the_frames_no_fitted_frame_matches_byte_for_byte():
    unseen_in = load_recipe_script("probe_q_star").unseen_in
    frames = np.zeros((3, 2, 2, 3), np.uint8)
    frames[1, 0, 0, 0] = 1
    frames[2, 1, 1, 2] = 255
    assert unseen_in(frames, frames[[0, 2]]).tolist() == [False, True, False]


def test_rate_by_steps_bins_states_by_their_distance_to_the_goal():
    rate_by_steps = load_recipe_script("probe_q_star").rate_by_steps
    gamma = 0.9
    q_star = torch.tensor([[1.0, 0.9], [0.9, 0.81], [0.81, 0.9], [gamma**2, gamma**3], [gamma**11, gamma**12]])
    correct = torch.tensor([1.0, 0.0, 1.0, 0.0, 1.0])
    assert rate_by_steps(correct, q_star, gamma) == {"1": {"rate": 1.0, "states": 1}, "2": {"rate": 0.5, "states": 2},
                                                     "3-4": {"rate": 0.0, "states": 1}, "9+": {"rate": 1.0, "states": 1}}


def test_probe_fits_the_encoder_on_its_first_encoder_states_as_training_fits_it_on_its_warm_up(monkeypatch):
    module = load_recipe_script("probe_q_star")
    fitted_on = []
    make_encoder = module.make_encoder

    def recording_make_encoder(*args, **kwargs):
        encoder = make_encoder(*args, **kwargs)
        fit = encoder.fit_
        encoder.fit_ = lambda x: (fitted_on.append(len(x)), fit(x))[1]
        return encoder

    monkeypatch.setattr(module, "make_encoder", recording_make_encoder)
    maze = load_config(ROOT / "torchrl_elm" / "recipes" / "maze_helm.yaml",
                       overrides=["model_kwargs.hidden_sizes=[32]", "model_kwargs.num_features=128"])
    row = module.probe(maze, train_states=300, test_states=100, seed=0, encoder_states=120)
    assert fitted_on == [120] and row["encoder_fit_states"] == 120 and row["train_states"] == 300
    module.probe(maze, train_states=300, test_states=100, seed=0)
    assert fitted_on == [120, 300]
    for bad in (0, 301):
        with pytest.raises(ValueError, match=rf"encoder_states must be between 1 and train_states \(300\), got {bad}"):
            module.probe(maze, train_states=300, test_states=100, seed=0, encoder_states=bad)


def test_probe_runs_the_fits_greedy_policy_and_can_fit_every_action_of_each_state():
    probe = load_recipe_script("probe_q_star").probe
    maze = load_config(ROOT / "torchrl_elm" / "recipes" / "maze_elm.yaml", overrides=["model_kwargs.num_features=256"])
    one = probe(maze, train_states=600, test_states=100, seed=0, episodes=10)
    assert one["fitted_actions"] == "one random per state" and one["greedy_episodes"] == 10
    # nearly every held-out action optimal, and yet a wrong one on the way loops the greedy walk
    assert one["test_optimal_action_rate"] > 0.9 and one["greedy_success_rate"] < 1.0
    every = probe(maze, train_states=600, test_states=100, seed=0, all_actions=True, episodes=10)
    assert every["fitted_actions"] == "all" and every["greedy_success_rate"] == 1.0
    reach = load_config(ROOT / "torchrl_elm" / "recipes" / "target_reach_helm.yaml",
                        overrides=["env_kwargs.num_targets=null", "model_kwargs.hidden_sizes=[64]",
                                   "model_kwargs.num_features=256"])
    hard = probe(reach, train_states=600, test_states=200, seed=0, episodes=10)
    assert hard["greedy_success_rate"] < 0.5  # 600 states of 576 x 576: far from every target
    hard_every = probe(reach, train_states=600, test_states=200, seed=0, all_actions=True)
    assert "greedy_success_rate" not in hard_every
    assert hard_every["test_optimal_action_rate"] > hard["test_optimal_action_rate"]  # 5 targets per state, not 1
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match=rf"episodes must be an int >= 0, got {bad!r}"):
            probe(maze, train_states=50, test_states=10, seed=0, episodes=bad)


def test_probe_can_fit_q_by_fitted_q_iteration_over_the_states_exact_transitions():
    probe = load_recipe_script("probe_q_star").probe
    maze = load_config(ROOT / "torchrl_elm" / "recipes" / "maze_elm.yaml", overrides=["model_kwargs.num_features=256"])
    exact = probe(maze, train_states=600, test_states=100, seed=0, all_actions=True)
    one_round = probe(maze, train_states=600, test_states=100, seed=0, all_actions=True, bellman_rounds=1)
    iterated = probe(maze, train_states=600, test_states=100, seed=0, all_actions=True, bellman_rounds=40,
                     episodes=10)
    assert exact["targets"] == "exact Q*" and iterated["targets"] == "40 rounds of fitted Q-iteration"
    # one round knows only the reward one step away; forty carry it across the maze to Q*
    assert one_round["train_q_rmse"] > 0.3 and one_round["test_optimal_action_rate"] < 0.5
    assert iterated["train_q_rmse"] < 0.1 and iterated["test_optimal_action_rate"] > 0.9
    assert iterated["greedy_success_rate"] == 1.0
    for bad in (-1, 2.0, True):
        with pytest.raises(ValueError, match=rf"bellman_rounds must be an int >= 0, got {bad!r}"):
            probe(maze, train_states=50, test_states=10, seed=0, bellman_rounds=bad)
