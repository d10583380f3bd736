"""num_envs: batched training envs and batched evaluation, with the same episodes as one env."""

from __future__ import annotations

import pytest
import torch

from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.evaluation import evaluate, final_eval_seeds
from torchrl_elm.pipeline import make_agent, make_env, make_eval_env
from torchrl_elm.train import train

MAZE = ["env_kwargs.size=5", "image_size=16", "model_kwargs.num_features=32"]


@pytest.mark.parametrize("env_id, overrides, key", [("torchrl_elm/Maze-v0", MAZE, "pixels"),
                                                     ("CartPole-v1", [], "observation")])
def test_a_batched_env_keeps_the_single_envs_keys_and_specs(env_id, overrides, key):
    cfg = load_config(env=env_id, model="elm", overrides=overrides)
    single, batched = make_env(cfg, seed=0), make_env(cfg, seed=0, num_envs=3)
    assert batched.batch_size == torch.Size([3])
    assert batched.observation_spec_unbatched[key] == single.observation_spec[key]
    assert batched.action_spec_unbatched == single.action_spec
    assert batched.rollout(4)[key].shape[:2] == (3, 4)


@pytest.mark.parametrize("env_id, overrides", [("torchrl_elm/Maze-v0", MAZE), ("CartPole-v1", [])])
def test_a_batched_evaluation_plays_the_episodes_of_single_envs(env_id, overrides):
    cfg = load_config(env=env_id, model="elm", overrides=overrides)
    env = make_env(cfg, seed=0)
    agent = make_agent(cfg, env)
    agent.encoder.fit_(env.rollout(50)[agent.obs_key])
    agent.head.beta.normal_(generator=torch.Generator().manual_seed(0))
    seeds = final_eval_seeds(0, 5)
    one_by_one = evaluate(agent.greedy, make_env(cfg, seed=seeds[0]), seeds=seeds)
    batched = evaluate(agent.greedy, make_eval_env(cfg, seeds), seeds=seeds)
    assert batched.returns == one_by_one.returns
    assert batched.lengths == one_by_one.lengths
    assert batched.successes == one_by_one.successes


def test_a_batched_evaluation_does_not_depend_on_the_evaluations_before_it():
    # TorchRL's VecGymEnvTransform keeps the auto-reset observations of the envs that ended at
    # an evaluation's last step and wrote them over the next reset's: the next evaluation's
    # first observations came from the episodes after the seeded ones. (CartPole: episodes of
    # different lengths, so that some envs end at the last step and others before it.)
    cfg = load_config(env="CartPole-v1", model="elm")
    env = make_env(cfg, seed=0)
    agent = make_agent(cfg, env)
    agent.encoder.fit_(env.rollout(50)[agent.obs_key])
    seeds = final_eval_seeds(0, 5)
    fresh, reused = [], []
    eval_env = make_eval_env(cfg, seeds)
    for draw in range(4):
        agent.head.beta.normal_(generator=torch.Generator().manual_seed(draw))
        fresh.append(evaluate(agent.greedy, make_eval_env(cfg, seeds), seeds=seeds).lengths)
        reused.append(evaluate(agent.greedy, eval_env, seeds=seeds).lengths)
    assert reused == fresh and len({tuple(lengths) for lengths in fresh}) > 1


def test_a_batched_evaluation_needs_one_env_per_consecutive_seed():
    cfg = load_config(env="CartPole-v1", model="elm")
    agent = make_agent(cfg, make_env(cfg, seed=0))
    with pytest.raises(ValueError, match=r"batch size \(3,\)"):
        evaluate(agent.greedy, make_env(cfg, seed=0, num_envs=2), seeds=[0, 1, 2])
    with pytest.raises(ValueError, match="consecutive seeds"):
        evaluate(agent.greedy, make_env(cfg, seed=0, num_envs=2), seeds=[0, 5])


def test_training_with_several_envs_counts_frames_over_all_of_them(tmp_path):
    cfg = load_config(env="torchrl_elm/Maze-v0", model="elm", out=str(tmp_path), num_envs=4, overrides=[
        *MAZE, "frames=240", "frames_per_batch=40", "init_random_frames=38", "encoder_fit_frames=0",
        "eval_interval=80", "eval_episodes=3", "bellman_iterations=2", "progress=false", "logger=none"])
    summary = train(cfg)
    assert summary["frames"] == 240 and summary["num_envs"] == 4
    assert 0.0 <= summary["eval_success_rate"] <= 1.0


def test_frames_per_batch_must_be_a_multiple_of_num_envs():
    with pytest.raises(ConfigError, match="frames_per_batch=500 must be a multiple of num_envs=3"):
        load_config(num_envs=3)


def test_making_batched_envs_draws_nothing_from_the_runs_torch_rng():
    # GymWrapper checks a vector env's specs with random actions until an episode ends (on a
    # 5 x 5 maze, sometimes at once): drawn from the global stream, equal seeds gave unequal runs
    cfg = load_config(env="torchrl_elm/Maze-v0", model="dqn", overrides=["env_kwargs.size=5", "image_size=16"])
    for _ in range(3):
        torch.manual_seed(0)
        before = torch.get_rng_state()
        make_env(cfg, seed=0, num_envs=4)
        make_eval_env(cfg, final_eval_seeds(0, 4))
        assert torch.equal(torch.get_rng_state(), before)
