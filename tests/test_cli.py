"""CLI smoke runs for every model (in-process, tiny budgets), checkpoint round trip, bad input."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium import spaces

from torchrl_elm.cli import main

TINY = ["--set", "frames=120", "--set", "frames_per_batch=40", "--set", "init_random_frames=40",
        "--set", "encoder_fit_frames=40", "--set", "eval_interval=80", "--set", "eval_episodes=2",
        "--set", "bellman_iterations=2", "--set", "progress=false"]
TINY_MODELS = {
    "elm": ["--set", "model_kwargs.num_features=32"],
    "helm": ["--set", "model_kwargs.hidden_sizes=[16]", "--set", "model_kwargs.num_features=32"],
    "lrf": ["--set", "model_kwargs.num_maps=2"],
    "kpelm": ["--set", "model_kwargs.num_maps=2", "--set", "model_kwargs.num_features=32"],
    "chelm": ["--set", "model_kwargs.helm.hidden_sizes=[16]", "--set", "model_kwargs.helm.num_features=32"],
}
SUMMARY_KEYS = {"env", "model", "seed", "frames", "train_seconds", "eval_episodes", "eval_return_mean",
                "eval_return_std", "eval_success_rate", "threshold", "solve_frames", "solve_seconds"}


KEYPOINT_CHELM = [*TINY_MODELS["chelm"], "--set", "model_kwargs.keypoints={num_maps: 2}"]


@pytest.mark.parametrize("model, model_args", [*TINY_MODELS.items(), ("chelm", KEYPOINT_CHELM)],
                         ids=[*TINY_MODELS, "chelm-keypoints"])
def test_train_every_model_on_a_pixel_maze_then_eval_reproduces_it(model, model_args, tmp_path, capsys):
    out = tmp_path / model
    argv = ["train", "--env", "torchrl_elm/Maze-v0", "--model", model, "--out", str(out), "--seed", "3",
            "--set", "env_kwargs.size=5", "--set", "image_size=16", *TINY, *model_args]
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    assert summary["model"] == model and summary["frames"] == 120 and summary["threshold"] == 0.9
    assert 0.0 <= summary["eval_success_rate"] <= 1.0
    resolved = yaml.safe_load((out / "config.yaml").read_text())
    assert resolved["model"] == model and resolved["seed"] == 3 and resolved["env_kwargs"] == {"size": 5}
    assert "results:" in capsys.readouterr().out
    assert main(["eval", "--checkpoint", str(out), "--video", str(out / "greedy.gif")]) == 0
    evaluation = json.loads(capsys.readouterr().out)
    assert evaluation["return_mean"] == pytest.approx(summary["eval_return_mean"], abs=0)
    assert evaluation["success_rate"] == pytest.approx(summary["eval_success_rate"], abs=0)
    assert (out / "greedy.gif").stat().st_size > 0


def test_vector_env_with_a_yaml_config(tmp_path, capsys):
    config = tmp_path / "cartpole.yaml"
    config.write_text(yaml.safe_dump({"env": "CartPole-v1", "model": "elm", "threshold": 475.0,
                                      "model_kwargs": {"num_features": 16}}))
    assert main(["train", "--config", str(config), "--out", str(tmp_path / "run"), *TINY]) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["env"] == "CartPole-v1" and summary["eval_success_rate"] is None
    assert summary["threshold"] == 475.0


@pytest.mark.parametrize(
    "argv, message",
    [
        (["train", "--env", "NoSuchEnv-v9"], "unknown or unusable env id 'NoSuchEnv-v9'"),
        (["train", "--env", "NoSuchEnv-v9"], "is made as 'module:EnvId' (Gymnasium imports module first)"),
        (["train", "--set", "bogus=1"], "unknown config key 'bogus'"),
        (["train", "--set", "frames=many"], "frames must be an integer, got 'many'"),
        (["train", "--set", "ridge=-1"], "ridge must be > 0"),
        (["train", "--set", "noequals"], "--set expects KEY=VALUE"),
        (["train", "--env", "CartPole-v1", "--obs-key", "pixels", "--set", "model=elm"],
         "observation key 'pixels' does not exist"),
        (["train", "--env", "Pendulum-v1", "--set", "model=elm"], "continuous action space"),
        (["train", "--config", "/no/such/file.yaml"], "config file not found"),
        (["eval", "--checkpoint", "/no/such/run"], "no checkpoint at"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(argv, message, capsys, tmp_path):
    argv = [*argv, "--out", str(tmp_path / "x")] if argv[0] == "train" else argv
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err
    assert len(err.splitlines()) == 1 and "Traceback" not in err


def test_unknown_model_is_rejected_by_argparse(capsys):
    with pytest.raises(SystemExit) as info:
        main(["train", "--model", "transformer"])
    assert info.value.code == 2
    assert "invalid choice: 'transformer'" in capsys.readouterr().err


def test_continuous_actions_through_action_discretizer(tmp_path):
    out = tmp_path / "pendulum"
    argv = ["train", "--env", "Pendulum-v1", "--model", "elm", "--out", str(out), "--set", "discretize=5", *TINY,
            *TINY_MODELS["elm"]]
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["threshold"] is None and summary["solve_frames"] is None


def test_a_budget_with_no_frames_after_warm_up_is_rejected(tmp_path, capsys):
    argv = ["train", "--env", "CartPole-v1", "--model", "elm", "--out", str(tmp_path / "r"),
            "--set", "frames=500", "--set", "init_random_frames=1000", "--set", "progress=false"]
    assert main(argv) == 2
    assert "leaves no frames after the 1000 warm-up frames" in capsys.readouterr().err


class TinyRenderEnv(gym.Env):
    """A vector-observation env that only shows its state through ``render()``."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, render_mode=None):
        self.render_mode = render_mode
        self.observation_space = spaces.Box(-1, 1, (2,), np.float32)
        self.action_space = spaces.Discrete(2)
        self.x = 0

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.x = 0
        return np.zeros(2, np.float32), {}

    def step(self, action):
        self.x += 1 if action else -1
        return np.array([self.x / 3, 0], np.float32), float(self.x >= 3), abs(self.x) >= 3, False, {}

    def render(self):
        image = np.zeros((16, 16, 3), np.uint8)
        image[:, 8 + 2 * self.x] = 255
        return image


def test_from_pixels_observes_render_frames(tmp_path):
    if "TinyRender-v0" not in gym.registry:
        gym.register("TinyRender-v0", entry_point=TinyRenderEnv, max_episode_steps=20)
    out = tmp_path / "pixels"
    argv = ["train", "--env", "TinyRender-v0", "--from-pixels", "--model", "lrf", "--out", str(out),
            "--set", "image_size=16", "--set", "model_kwargs.num_maps=2", *TINY]
    assert main(argv) == 0
    assert yaml.safe_load((out / "config.yaml").read_text())["from_pixels"] is True


def test_module_prefixed_env_id(tmp_path):
    out = tmp_path / "prefixed"
    argv = ["train", "--env", "envs:torchrl_elm/Maze-v0", "--model", "elm", "--out", str(out),
            "--set", "env_kwargs.size=5", "--set", "image_size=16", *TINY, *TINY_MODELS["elm"]]
    assert main(argv) == 0
    assert json.loads((out / "summary.json").read_text())["threshold"] == 0.9


def test_chelm_loads_a_saved_trunk_with_its_own_architecture(tmp_path):
    from torchrl_elm.modules import ConvTrunk

    path = tmp_path / "trunk.pt"
    ConvTrunk(in_channels=3, channels=(4, 8), kernel_sizes=(3, 3), strides=(2, 2)).save(path)
    out = tmp_path / "chelm"
    argv = ["train", "--env", "torchrl_elm/Maze-v0", "--model", "chelm", "--out", str(out),
            "--set", "env_kwargs.size=5", "--set", "image_size=16", "--set", f"model_kwargs.trunk={path}",
            *TINY, *TINY_MODELS["chelm"]]
    assert main(argv) == 0


def test_train_help_lists_every_config_field_with_its_docstring_and_default(capsys):
    import dataclasses

    from torchrl_elm.config import TrainConfig
    from torchrl_elm.config_docs import field_docs

    with pytest.raises(SystemExit) as info:
        main(["train", "--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    flat = " ".join(text.split())
    docs = field_docs()
    assert set(docs) == {f.name for f in dataclasses.fields(TrainConfig)}, "every field has a docstring"
    for f in dataclasses.fields(TrainConfig):
        assert f"\n  {f.name}: " in text
        assert " ".join(docs[f.name].replace("``", "").split()[:6]) in flat, f.name
    assert "  ridge: float = 0.001\n" in text and "  preset: 'none' | 'atari' = 'none'\n" in text
    assert "  tags: list[str] = []\n" in text and "--wandb-project" in text and "--set KEY=VALUE" in text


def test_preset_and_wandb_flags_reach_the_config():
    from torchrl_elm.cli import _config, _parser

    args = _parser().parse_args(["train", "--preset", "atari", "--wandb-project", "p", "--wandb-entity", "e",
                                 "--wandb-group", "g", "--tags", "a", "b", "--set", "image_size=64"])
    cfg = _config(args)
    assert (cfg.preset, cfg.image_size, cfg.frame_stack) == ("atari", 64, 4)
    assert (cfg.wandb_project, cfg.wandb_entity, cfg.wandb_group, cfg.tags) == ("p", "e", "g", ["a", "b"])


def test_a_tags_value_that_is_not_a_list_of_strings_is_rejected(capsys, tmp_path):
    assert main(["train", "--set", "tags=[1, 2]", "--out", str(tmp_path / "x")]) == 2
    assert "tags[0] must be a string, got 1" in capsys.readouterr().err


def test_config_docs_examples_run():
    import doctest

    from torchrl_elm import config_docs

    result = doctest.testmod(config_docs)
    assert result.attempted >= 2 and result.failed == 0
