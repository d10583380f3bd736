"""Gymnasium / TorchRL API conformance of the five environments."""

from __future__ import annotations

import functools
import pickle

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from torchrl.data import Unbounded
from torchrl.envs import GymEnv, GymWrapper, ParallelEnv
from torchrl.envs.libs.gym import default_info_dict_reader
from torchrl.envs.utils import check_env_specs

import envs
from envs.torchrl_env import make_torchrl_env
from tests.envs.helpers import ENV_IDS, make


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env(env_id):
    check_env(make(env_id).unwrapped, skip_render_check=False)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_registration(env_id):
    spec = gym.spec(env_id)
    assert spec.max_episode_steps is not None and spec.max_episode_steps > 0
    assert spec.reward_threshold is not None
    env = gym.make(f"envs:{env_id}")  # the module:EnvId form imports the package
    assert env.spec.id == env_id


def test_double_import_does_not_reregister():
    import importlib

    importlib.reload(envs)  # would raise / warn on a second gymnasium.register
    assert all(env_id in gym.registry for env_id in ENV_IDS)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_observation_and_info(env_id):
    env = make(env_id)
    obs, info = env.reset(seed=0)
    assert obs.shape == (64, 64, 3) and obs.dtype == np.uint8
    assert env.observation_space.contains(obs)
    assert info["is_success"].dtype == np.bool_ and not info["is_success"]
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert obs.shape == (64, 64, 3) and obs.dtype == np.uint8
        assert isinstance(reward, float)
        assert "is_success" in info and info["is_success"].dtype == np.bool_
        if terminated or truncated:
            env.reset()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_image_size_and_render(env_id):
    env = make(env_id, image_size=32, render_mode="rgb_array", render_size=96)
    obs, _ = env.reset(seed=1)
    assert obs.shape == (32, 32, 3)
    frame = env.render()
    assert frame.shape == (96, 96, 3) and frame.dtype == np.uint8
    np.testing.assert_array_equal(frame[::3, ::3], obs)
    same = make(env_id, render_mode="rgb_array")
    obs, _ = same.reset(seed=1)
    np.testing.assert_array_equal(same.render(), obs)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_determinism(env_id):
    def rollout(seed):
        env = make(env_id)
        rng = np.random.default_rng(0)
        frames = [env.reset(seed=seed)[0]]
        for _ in range(20):
            obs, _, terminated, truncated, _ = env.step(int(rng.integers(env.action_space.n)))
            frames.append(obs)
            if terminated or truncated:
                frames.append(env.reset()[0])
        return np.stack(frames)

    a, b, c = rollout(3), rollout(3), rollout(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_torchrl_check_env_specs_and_is_success(env_id):
    env = make_torchrl_env(env_id)
    check_env_specs(env)
    env.set_seed(0)
    # Random actions may finish an episode within 4 steps: keep going through the auto-reset.
    td = env.rollout(4, break_when_any_done=False)
    assert td["pixels"].shape == (4, 64, 64, 3) and td["pixels"].dtype == torch.uint8
    assert td["next", "is_success"].dtype == torch.bool


def test_default_info_dict_reader_documented_recipe():
    env = GymEnv("torchrl_elm/Maze-v0", size=5)
    spec = [Unbounded((), dtype=torch.bool)]
    env.set_info_dict_reader(default_info_dict_reader(["is_success"], spec=spec))
    check_env_specs(env)
    td = env.reset()
    assert "is_success" in td.keys()


def test_is_success_reaches_the_tensordict_on_success():
    gym_env = gym.make("torchrl_elm/SlidePuzzle-v0", scramble_depth=1)
    env = GymWrapper(gym_env, categorical_action_encoding=True)
    env.set_info_dict_reader(
        default_info_dict_reader(["is_success"], spec=[Unbounded((), dtype=torch.bool)])
    )
    td = env.reset()
    assert not td["is_success"].item()
    td["action"] = torch.tensor(gym_env.unwrapped.optimal_actions()[0])
    td = env.step(td)
    assert td["next", "is_success"].item() and td["next", "terminated"].item()
    assert td["next", "reward"].item() == 1.0


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_vector_env(env_id):
    vec = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync")
    obs, info = vec.reset(seed=0)
    assert obs.shape == (2, 64, 64, 3)
    for _ in range(3):
        obs, reward, terminated, truncated, info = vec.step(vec.action_space.sample())
    assert info["is_success"].dtype == np.bool_ and info["is_success"].shape == (2,)
    vec.close()


def test_torchrl_parallel_env():
    # fork keeps the test short (spawn re-imports torch in each worker: ~10 s on 2 cores)
    make = functools.partial(make_torchrl_env, "torchrl_elm/Maze-v0", size=5)
    assert pickle.loads(pickle.dumps(make)).func is make_torchrl_env  # spawn-safe constructor
    env = ParallelEnv(2, make, mp_start_method="fork")
    try:
        env.set_seed(0)
        td = env.rollout(3, break_when_any_done=False)
        assert td["pixels"].shape == (2, 3, 64, 64, 3)
        assert td["next", "is_success"].shape == (2, 3)
    finally:
        env.close()
