"""Any Gymnasium env: user wrappers, render-only pixels, unconvertible spaces, the Atari preset,
multi-dimensional continuous actions. Every env is a tiny one defined here."""

from __future__ import annotations

import doctest
import importlib.util
import json

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces

from torchrl_elm import action_product, atari, env_wrappers
from torchrl_elm.cli import main
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.pipeline import make_agent, make_env

TINY = ["frames=160", "frames_per_batch=40", "init_random_frames=40", "encoder_fit_frames=0",
        "eval_interval=80", "eval_episodes=2", "bellman_iterations=2", "progress=false", "logger=none",
        "model_kwargs.num_features=16"]


class TextObservationEnv(gym.Env):
    """A Dict observation holding a ``Text`` space (TorchRL has no spec for it); renders its state."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 8}

    def __init__(self, render_mode=None):
        self.render_mode = render_mode
        self.observation_space = spaces.Dict(text=spaces.Text(8), x=spaces.Discrete(7))
        self.action_space = spaces.Discrete(2)
        self.x = 3

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.x = 3
        return {"text": "start", "x": self.x}, {}

    def step(self, action):
        self.x += 1 if action else -1
        done = self.x in (0, 6)
        return {"text": "step", "x": self.x}, float(self.x == 6), done, False, {}

    def render(self):
        image = np.zeros((16, 16, 3), np.uint8)
        image[:, 2 * self.x] = 255
        return image


class FakeAtariEnv(gym.Env):
    """An Atari-shaped env: 210 × 160 RGB frames, 6 actions (0 = NOOP), 10 lives in ``info``, one lost
    every 10 frames."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 8}

    def __init__(self, render_mode=None):
        self.render_mode = render_mode
        self.observation_space = spaces.Box(0, 255, (210, 160, 3), np.uint8)
        self.action_space = spaces.Discrete(6)
        self.t = self.lives = 0

    def _obs(self):
        frame = np.zeros((210, 160, 3), np.uint8)
        frame[(7 * self.t) % 210] = 255
        return frame

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.t, self.lives = 0, 10
        return self._obs(), {"lives": self.lives}

    def step(self, action):
        self.t += 1
        if self.t % 10 == 0:
            self.lives -= 1
        return self._obs(), 5.0 * (action == 2) - 3.0 * (action == 3), self.lives == 0, False, {"lives": self.lives}


TARGET = np.array([0.5, -0.5], np.float32)


class ReachEnv(gym.Env):
    """A 2-d continuous action; the reward is highest for the action nearest ``TARGET``."""

    def __init__(self):
        self.observation_space = spaces.Box(-1, 1, (2,), np.float32)
        self.action_space = spaces.Box(-1, 1, (2,), np.float32)
        self.t = 0

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return TARGET.copy(), {}

    def step(self, action):
        self.t += 1
        self.last_action = np.asarray(action)
        return TARGET.copy(), -float(np.abs(action - TARGET).sum()), False, self.t >= 10, {}


class Box4Env(ReachEnv):
    def __init__(self):
        super().__init__()
        self.action_space = spaces.Box(-1, 1, (4,), np.float32)


class NegateReward(gym.RewardWrapper):
    """A wrapper defined in a test module, reached by its import path."""

    def reward(self, reward):
        return -reward


def negate_reward(env):
    """A wrapper factory (a callable env -> env), reached by its import path."""
    return NegateReward(env)


def not_an_env(env):
    """A callable that does not return an env."""
    return 42


for env_id, entry_point in [("TextObs-v0", TextObservationEnv), ("FakeAtari-v0", FakeAtariEnv),
                            ("Reach-v0", ReachEnv), ("Box4-v0", Box4Env)]:
    if env_id not in gym.registry:
        gym.register(env_id, entry_point=entry_point, max_episode_steps=50)


# ------------------------------------------------------------------ wrappers
@pytest.mark.parametrize("entry", [
    {"wrapper": "gymnasium.wrappers:TimeLimit", "kwargs": {"max_episode_steps": 7}},
    {"wrapper": "gymnasium.wrappers.TimeLimit", "kwargs": {"max_episode_steps": 7}},
])
def test_env_wrappers_apply_in_order_before_torchrl(entry):
    cfg = load_config(env="CartPole-v1", model="elm",
                      env_wrappers=[entry, "tests.test_any_env:NegateReward", "tests.test_any_env.negate_reward"])
    gym_env, rendered = env_wrappers.make_gym_env(cfg)
    assert not rendered and isinstance(gym_env, NegateReward) and isinstance(gym_env.env, NegateReward)
    rollout = make_env(cfg, seed=0).rollout(100, break_when_any_done=False)
    assert rollout["next", "reward"].eq(1.0).all(), "two negations give CartPole's +1 back"
    assert rollout["next", "truncated"].nonzero()[:, 0].tolist()[:2] == [6, 13], "TimeLimit(7)"


def test_env_wrappers_apply_to_every_batched_env():
    cfg = load_config(env="CartPole-v1", model="elm", num_envs=2, overrides=["frames_per_batch=40"],
                      env_wrappers=["tests.test_any_env:NegateReward"])
    rollout = make_env(cfg, seed=0, num_envs=2).rollout(5)
    assert rollout["next", "reward"].eq(-1.0).all()


@pytest.mark.parametrize("entry, message", [
    ("no_such_module_xyz:Wrapper", "env_wrappers entry 'no_such_module_xyz:Wrapper' cannot be imported"),
    ("gymnasium.wrappers:NoSuchWrapper", "cannot be imported"),
    ("collections:OrderedDict", "is the class OrderedDict, expected a gymnasium.Wrapper subclass"),
    ("math:pi", "is a float, expected a gymnasium.Wrapper subclass or a callable"),
    ("TimeLimit", "must be an import path 'module.path:ClassName'"),
    ("tests.test_any_env:not_an_env", "returned a int, expected a gymnasium.Env"),
    ({"wrapper": "gymnasium.wrappers:TimeLimit", "kwargs": {"bogus": 1}}, "bad kwargs {'bogus': 1}"),
])
def test_a_bad_wrapper_is_a_config_error_naming_it(entry, message):
    cfg = load_config(env="CartPole-v1", model="elm", env_wrappers=[entry])
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace("{", r"\{")):
        make_env(cfg, seed=0)


@pytest.mark.parametrize("value, message", [
    ("gymnasium.wrappers:TimeLimit", "env_wrappers must be a list"),
    ([{"wrap": "x:Y"}], r"env_wrappers\[0\] must be an import path or"),
    ([{"wrapper": "x:Y", "args": [1]}], r"env_wrappers\[0\] has unknown keys \['args'\]"),
    ([{"wrapper": "x:Y", "kwargs": [1]}], r"env_wrappers\[0\].kwargs must be a mapping"),
])
def test_a_malformed_wrapper_entry_is_rejected_by_the_config(value, message):
    with pytest.raises(ConfigError, match=message):
        load_config(env_wrappers=value)


# ------------------------------------------------------------------ spaces TorchRL cannot convert
def test_from_pixels_observes_only_the_render_of_an_unconvertible_observation(tmp_path):
    cfg = load_config(env="TextObs-v0", model="elm", from_pixels=True, image_size=16, out=str(tmp_path / "run"),
                      overrides=TINY)
    env = make_env(cfg, seed=0)
    assert [k for k in env.observation_spec.keys() if k not in ("episode_reward", "step_count")] == ["pixels"]
    assert env.rollout(3)["pixels"].shape == (3, 3, 16, 16)
    assert make_env(cfg, seed=0, num_envs=2).rollout(3)["pixels"].shape == (2, 3, 3, 16, 16)
    assert main(["train", "--env", "TextObs-v0", "--from-pixels", "--model", "elm", "--out", str(tmp_path / "cli"),
                 "--set", "image_size=16", *[a for o in TINY for a in ("--set", o)]]) == 0
    assert json.loads((tmp_path / "cli" / "summary.json").read_text())["frames"] == 160


def test_an_unconvertible_observation_without_from_pixels_names_the_key_and_the_fix(capsys, tmp_path):
    assert main(["train", "--env", "TextObs-v0", "--model", "elm", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "observation 'observation/text' of space Text(" in err and "pass --from-pixels" in err
    assert not (tmp_path / "x").exists()


def test_unconvertible_space_walks_dicts_and_tuples():
    assert env_wrappers.unconvertible_space(spaces.Box(0, 1, (2,))) is None
    nested = spaces.Dict(a=spaces.Tuple((spaces.Discrete(2), spaces.Graph(spaces.Box(0, 1, (1,)), None))))
    key, space = env_wrappers.unconvertible_space(nested)
    assert key == "observation/a/1" and isinstance(space, spaces.Graph)


# ------------------------------------------------------------------ Atari preset
def test_the_atari_preset_sets_the_image_defaults_under_the_users_values():
    cfg = load_config(env="FakeAtari-v0", preset="atari")
    assert (cfg.grayscale, cfg.image_size, cfg.frame_stack) == (True, 84, 4)
    assert load_config(env="FakeAtari-v0", preset="atari", overrides=["image_size=42"]).image_size == 42
    with pytest.raises(ConfigError, match=r"preset must be one of \['none', 'atari'\], got 'mujoco'"):
        load_config(preset="mujoco")


def test_the_atari_preset_preprocesses_like_torchrls_dqn_example(tmp_path):
    cfg = load_config(env="FakeAtari-v0", preset="atari", model="elm", out=str(tmp_path / "run"), overrides=TINY)
    env = make_env(cfg, seed=0)
    assert env.observation_spec["pixels"].shape == (4, 84, 84)
    rollout = env.rollout(12, policy=lambda td: td.set("action", env.action_spec.encode(2)))
    assert rollout["next", "reward"].eq(1.0).all(), "reward 4 × 5 per skipped step, clipped to its sign"
    lost = rollout["next", atari.END_OF_LIFE].squeeze(-1)
    # 12 steps of 4 frames, a life lost every 10 frames: 4 or 5 lost lives, the game (100 frames) goes on
    assert 4 <= int(lost.sum()) <= 5 and not rollout["next", "terminated"].any()
    agent = make_agent(cfg, env)
    assert agent.loss.tensor_keys.terminated == atari.END_OF_LIFE
    evaluation = make_env(cfg, seed=0, evaluation=True)
    scored = evaluation.rollout(3, policy=lambda td: td.set("action", evaluation.action_spec.encode(2)))
    assert scored["next", "reward"].eq(20.0).all(), "evaluations score the game's own rewards"
    summary = main(["train", "--env", "FakeAtari-v0", "--set", "preset=atari", "--model", "elm",
                    "--out", str(tmp_path / "cli"), *[a for o in TINY for a in ("--set", o)]])
    assert summary == 0


@pytest.mark.skipif(importlib.util.find_spec("ale_py") is not None, reason="ale_py is installed")
@pytest.mark.parametrize("env_id", ["ALE/Pong-v5", "ale_py:ALE/Pong-v5"])
def test_an_ale_id_without_ale_py_names_the_extra(env_id, capsys, tmp_path):
    assert main(["train", "--env", env_id, "--preset", "atari", "--out", str(tmp_path / "x")]) == 2
    assert f"env {env_id!r} is an Atari (ALE) id and needs ale_py: pip install 'torchrl_elm[atari]'" in (
        capsys.readouterr().err)


# ------------------------------------------------------------------ multi-dimensional actions
def test_a_2d_box_action_is_one_product_action_set():
    cfg = load_config(env="Reach-v0", model="elm", discretize=3)
    env = make_env(cfg, seed=0)
    assert env.action_spec.shape == (9,)
    for joint, expected in [(0, [-2 / 3, -2 / 3]), (5, [0.0, 2 / 3]), (7, [2 / 3, 0.0])]:
        td = env.reset().set("action", torch.nn.functional.one_hot(torch.tensor(joint), 9))
        env.step(td)
        np.testing.assert_allclose(env.base_env._env.unwrapped.last_action, expected, atol=1e-6)
    agent = make_agent(cfg, env)
    assert agent.head.out_features == 9


def test_training_on_a_2d_box_action(tmp_path):
    cfg = load_config(env="Reach-v0", model="elm", discretize=3, out=str(tmp_path), overrides=TINY)
    from torchrl_elm.train import train

    summary = train(cfg)
    assert summary["frames"] == 160 and np.isfinite(summary["eval_return_mean"])


def test_too_many_joint_actions_name_the_product_and_the_cap():
    cfg = load_config(env="Box4-v0", model="elm", discretize=9)
    with pytest.raises(ConfigError, match=r"discretize=9 over 4 action dimensions gives 9\*\*4 = 6561 joint "
                                          r"actions, more than the cap of 4096"):
        make_env(cfg, seed=0)


@pytest.mark.parametrize("module", [env_wrappers, atari, action_product])
def test_docstring_examples_run(module):
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 1 and result.failed == 0


def test_the_readme_wrappers_block_is_a_working_config(tmp_path):
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = text.split("## Any Gymnasium env", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"```yaml\n(.*?)```", section, flags=re.S)
    config = tmp_path / "wrapped.yaml"
    config.write_text("\n".join(line[2:] for line in block.splitlines()))  # the list item's indent
    cfg = load_config(config)
    gym_env, _ = env_wrappers.make_gym_env(cfg)
    assert type(gym_env).__name__ == "TimeLimit" and gym_env.spec.max_episode_steps == 200
    assert type(gym_env.env).__name__ == "NormalizeObservation"


def test_the_atari_preset_on_batched_envs(tmp_path):
    cfg = load_config(env="FakeAtari-v0", preset="atari", model="elm", num_envs=2, image_size=16,
                      out=str(tmp_path), overrides=TINY)
    rollout = make_env(cfg, seed=0, num_envs=2).rollout(12, break_when_any_done=False)
    assert rollout["pixels"].shape == (2, 12, 4, 16, 16)
    assert rollout["next", atari.END_OF_LIFE].shape == (2, 12, 1) and rollout["next", atari.END_OF_LIFE].any()
    from torchrl_elm.train import train

    assert train(cfg)["frames"] == 160


def test_a_preset_and_wrapped_env_pickles_for_a_resume_checkpoint():
    import pickle

    cfg = load_config(env="FakeAtari-v0", preset="atari", env_wrappers=["tests.test_any_env:NegateReward"])
    env = make_env(cfg, seed=0, num_envs=2)
    restored = pickle.loads(pickle.dumps(env.base_env._env))  # what resume_state saves
    assert restored.num_envs == 2 and isinstance(restored.envs[0], NegateReward)
