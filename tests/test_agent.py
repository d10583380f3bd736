"""torchrl_elm.Agent: learn (and learn more), predict on raw observations, evaluate, save / load."""

from __future__ import annotations

import re
from pathlib import Path

import gymnasium
import numpy as np
import pytest
import torch
from torchrl.envs import GymEnv

import torchrl_elm
import torchrl_elm.recipes
from tests.hostile.helpers import figures
from torchrl_elm import Agent
from torchrl_elm.agent_io import evaluate_checkpoint
from torchrl_elm.cli import main
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.errors import TrainingFailed
from torchrl_elm.learners import warmup_frames
from torchrl_elm.pipeline import make_env
from torchrl_elm.training_loop import TrainingLoop

TINY = {"frames": 200, "frames_per_batch": 50, "init_random_frames": 50, "encoder_fit_frames": 50,
        "eval_interval": 100, "eval_episodes": 1, "bellman_iterations": 2, "progress": False}
ELM = {"model": "elm", "model_kwargs": {"num_features": 16}}
# a new layout and goal every episode: varied pixels, and rewards within a few hundred random frames
MAZE = {"env": "torchrl_elm/Maze-v0", "env_kwargs": {"size": 5, "random_goal": True, "new_maze_each_episode": True},
        "image_size": 16}
DQN = {"model": "dqn", "batch_size": 8, "updates_per_batch": 1, "model_kwargs": {"hidden": [8]}}


def _rows(out, name):
    return (out / "logs" / out.name / "scalars" / f"{name}.csv").read_text().splitlines()


@pytest.mark.parametrize("model", [ELM, DQN], ids=["elm", "dqn"])
def test_learn_twice_goes_on_with_the_same_replay_epsilon_and_logs(tmp_path, model):
    agent = Agent(env="CartPole-v1", out=str(tmp_path / "run"), eps_frames=10_000, **model, **TINY).learn()
    assert agent.summary["frames"] == agent.frames == 200
    first = agent.replay_buffer.storage[:200].clone()
    eps = float(agent.parts.exploration.eps)
    first_episodes = _rows(agent.out, "train/episode_return")

    agent.learn(150)
    cfg = agent.config
    assert agent.summary["frames"] == agent.frames == cfg.frames == 350
    assert (agent.out / "summary.json").is_file() and load_config(agent.out / "config.yaml").frames == 350
    assert len(agent.replay_buffer) == 350
    assert (agent.replay_buffer.storage[:200] == first).all()  # the first call's transitions are kept
    # ε went on decaying from where it was, once per frame after the warm-up (it was not reset)
    decayed = cfg.eps_start - (cfg.eps_start - cfg.eps_end) * (350 - warmup_frames(cfg)) / cfg.eps_frames
    assert float(agent.parts.exploration.eps) == pytest.approx(decayed, abs=1e-5) and decayed < eps
    episodes = _rows(agent.out, "train/episode_return")
    assert episodes[: len(first_episodes)] == first_episodes and len(episodes) > len(first_episodes)
    frames = [int(row.split(",")[0]) for row in episodes]
    assert frames == sorted(frames) and frames[-1] <= 350  # each episode at the frame it finished
    lengths = [float(row.split(",")[1]) for row in _rows(agent.out, "train/episode_length")]
    assert len(lengths) == len(episodes) and all(n >= 1 for n in lengths)
    assert len(_rows(agent.out, "eval/seconds")) == len(_rows(agent.out, "eval/return_mean"))
    obs = np.stack([gymnasium.make("CartPole-v1").reset(seed=s)[0] for s in range(8)])
    assert (Agent.load(agent.out).predict(obs)[0] == agent.predict(obs)[0]).all()  # the run folder is this agent


def _raw_and_greedy(agent: Agent, base: GymEnv, seeds: list[int], key: str):
    """Raw observations of a transform-free env and the pipeline's greedy actions on the same states."""
    raws, actions = [], []
    for seed in seeds:
        base.set_seed(seed)
        raws.append(base.reset()[key].numpy())
        env = make_env(agent.config, seed=seed)
        actions.append(int(agent.parts.greedy(env.reset())["action"].argmax(-1)))
        env.close()
    return np.stack(raws), np.array(actions)


@pytest.mark.parametrize("setting, key", [({"env": "CartPole-v1"}, "observation"), (MAZE, "pixels"),
                                          ({**MAZE, "blur_sigma": 2.0}, "pixels"),
                                          ({**MAZE, "median_color_distance": True}, "pixels")],
                         ids=["cartpole", "pixel-maze", "blurred-pixel-maze", "colour-distance-maze"])
def test_predict_on_raw_observations_is_the_pipelines_greedy_action(tmp_path, setting, key):
    agent = Agent(out=str(tmp_path / "run"), **{**ELM, **TINY, **setting}).learn()
    base = GymEnv(agent.config.env, **agent.config.env_kwargs)
    raw, expected = _raw_and_greedy(agent, base, list(range(8)), key)
    assert raw.shape[1:] == gymnasium.make(agent.config.env, **agent.config.env_kwargs).observation_space.shape
    assert len(set(expected.tolist())) > 1  # the states call for different actions
    action, state = agent.predict(raw)
    assert state is None and action.dtype == np.int64 and (action == expected).all()
    single, _ = agent.predict(raw[3])
    assert single.shape == () and single == expected[3]


def test_stochastic_predict_follows_epsilon_greedy(tmp_path):
    agent = Agent(env="CartPole-v1", out=str(tmp_path / "run"), eps_start=1.0, eps_end=1.0, **ELM, **TINY).learn()
    obs = np.repeat(gymnasium.make("CartPole-v1").reset(seed=0)[0][None], 64, axis=0)
    assert len(set(agent.predict(obs)[0].tolist())) == 1
    assert set(agent.predict(obs, deterministic=False)[0].tolist()) == {0, 1}  # ε = 1: uniform actions


def test_save_and_load_round_trip_and_a_cli_run_folder_loads(tmp_path):
    agent = Agent(out=str(tmp_path / "run"), **{**ELM, **TINY, **MAZE}).learn()
    obs = np.stack([gymnasium.make(MAZE["env"], **MAZE["env_kwargs"]).reset(seed=s)[0] for s in range(6)])
    saved = Agent.load(agent.save(tmp_path / "copy"))
    assert (saved.predict(obs)[0] == agent.predict(obs)[0]).all()
    assert saved.summary == agent.summary and saved.config == agent.config
    assert saved.evaluate(episodes=2)["returns"] == agent.evaluate(episodes=2)["returns"]
    assert agent.evaluate()["return_mean"] == evaluate_checkpoint(agent.out)["return_mean"]
    with pytest.raises(RuntimeError, match="loaded from a saved run"):
        saved.learn()

    out = tmp_path / "cli"
    flags = [f"--set={k}={v}" for k, v in TINY.items()] + ["--set=model_kwargs.num_features=16"]
    assert main(["train", "--env", "CartPole-v1", "--model", "elm", "--out", str(out), *flags]) == 0
    loaded = Agent.load(out)
    assert loaded.summary["frames"] == 200 and loaded.predict(np.zeros(4, dtype=np.float32))[0].shape == ()


def test_a_recipe_name_a_yaml_path_and_a_config_build_the_same_agent_config(tmp_path):
    by_name = Agent("cartpole_elm", out=str(tmp_path / "a"), **TINY).config
    path = torchrl_elm.recipes.recipe_path("cartpole_elm")
    assert Agent(path, out=str(tmp_path / "a"), **TINY).config == by_name
    assert Agent(by_name).config == by_name and by_name.model_kwargs["num_features"] == 1024
    assert Agent(by_name, threads=None, threshold=None).config.threads is None  # None is a value, not "unset"
    assert Agent("cartpole_elm", out=tmp_path / "a", **TINY).config == by_name  # a pathlib.Path is a path too


def test_bad_inputs_are_clear_errors(tmp_path):
    with pytest.raises(ConfigError, match=r"unknown recipe 'maze_hlem'; known recipes: .*maze_helm"):
        Agent("maze_hlem")
    with pytest.raises(ConfigError, match="unknown config key 'frame' \\(did you mean 'frames'\\?\\)"):
        Agent("cartpole_elm", frame=300)
    agent = Agent(env="CartPole-v1", out=str(tmp_path / "run"), **ELM, **TINY)
    with pytest.raises(RuntimeError, match="call learn"):
        agent.predict(np.zeros(4, dtype=np.float32))
    with pytest.raises(ValueError, match="frames must be a positive int, got 0"):
        agent.learn(0)
    agent.learn()
    with pytest.raises(ValueError, match=r"shape \(3,\) does not fit 'CartPole-v1': expected \(4,\)"):
        agent.predict(np.zeros(3, dtype=np.float32))
    with pytest.raises(ValueError, match=r"expected \(4,\) \(one observation\) or \(batch, 4\)"):
        agent.predict(torch.zeros(2, 2, 4))


def test_the_readme_agent_example_is_five_lines_and_runs(tmp_path, monkeypatch):
    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = text.split("## Python API: the agent object", 1)[1].split("\n## ", 1)[0]
    (code,) = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len([line for line in code.splitlines() if line.strip()]) == 5
    assert code.count("frames=3000") == 1
    small = {k: v for k, v in {**TINY, **ELM}.items() if k not in ("frames", "model")}  # a tiny run of the recipe
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"small": small}
    exec(compile(code.replace("frames=3000", "frames=200, **small"), "README.md", "exec"), namespace)
    assert namespace["agent"].summary["frames"] == 1200 and namespace["action"].shape == ()
    assert load_config(tmp_path / "runs/cartpole/config.yaml").frames == 1200


def test_a_failure_in_a_later_budget_resumes_from_that_budgets_start(tmp_path, monkeypatch):
    settings = {"env": "CartPole-v1", **ELM, **TINY, "checkpoint_every": 100}
    reference = Agent(out=str(tmp_path / "ref"), **settings).learn().learn(100)
    agent = Agent(out=str(tmp_path / "run"), **settings).learn()

    def power_cut(self):
        raise RuntimeError("power cut")

    with monkeypatch.context() as patch:
        patch.setattr(TrainingLoop, "_update", power_cut)
        with pytest.raises(TrainingFailed, match="power cut") as info:
            agent.learn(100)
    assert info.value.checkpoint_frames == 200
    with pytest.raises(RuntimeError, match=r"continue it with Agent.resume\("):
        agent.learn(100)
    resumed = Agent.resume(tmp_path / "run").learn()
    assert figures(resumed.out) == figures(reference.out) and resumed.summary["frames"] == 300


def test_predict_refuses_a_frame_stacked_run(tmp_path):
    agent = Agent(env="CartPole-v1", out=str(tmp_path / "run"), frame_stack=2, **ELM, **TINY).learn()
    with pytest.raises(ValueError, match="frame_stack=2"):
        agent.predict(np.zeros(4, dtype=np.float32))
