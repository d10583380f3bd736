"""eval_env_kwargs: a run trains on one env setting and is scored on another (a start curriculum)."""

from __future__ import annotations

import json

from torchrl_elm.config import load_config
from torchrl_elm.pipeline import make_env, make_eval_env
from torchrl_elm.train import train

CURRICULUM = ["env_kwargs.min_scramble_depth=1", "eval_env_kwargs.min_scramble_depth=null"]
TINY = ["image_size=16", "model_kwargs.num_features=16", "progress=false", "frames=200", "frames_per_batch=40",
        "init_random_frames=40", "encoder_fit_frames=40", "eval_interval=80", "eval_episodes=2"]


def _puzzles(env):
    """The Gymnasium puzzles behind a TorchRL env of one or several envs."""
    gym_env = env.base_env._env
    return [e.unwrapped for e in getattr(gym_env, "envs", [gym_env])]


def test_evaluation_envs_take_eval_env_kwargs_over_env_kwargs():
    cfg = load_config(env="torchrl_elm/SlidePuzzle-v0", model="elm", overrides=[*CURRICULUM, "env_kwargs.scramble_depth=8"])
    train_depths = [(p.min_scramble_depth, p.scramble_depth) for p in _puzzles(make_env(cfg, seed=0, num_envs=2))]
    eval_depths = [(p.min_scramble_depth, p.scramble_depth) for p in _puzzles(make_eval_env(cfg, [5, 6, 7]))]
    assert train_depths == [(1, 8)] * 2 and eval_depths == [(8, 8)] * 3  # env_kwargs' other entries stay


def test_without_eval_env_kwargs_evaluations_score_the_training_setting():
    cfg = load_config(env="torchrl_elm/SlidePuzzle-v0", model="elm", overrides=["env_kwargs.min_scramble_depth=2"])
    assert cfg.env_kwargs_for(evaluation=True) == cfg.env_kwargs_for(evaluation=False) == {"min_scramble_depth": 2}
    assert [p.min_scramble_depth for p in _puzzles(make_eval_env(cfg, [0, 1]))] == [2, 2]


def test_a_run_with_eval_env_kwargs_records_them_and_finishes(tmp_path):
    cfg = load_config(env="torchrl_elm/SlidePuzzle-v0", model="elm", out=str(tmp_path / "run"),
                      overrides=[*CURRICULUM, *TINY])
    summary = train(cfg)
    assert summary["frames"] == 200
    written = load_config(tmp_path / "run" / "config.yaml")
    assert written.eval_env_kwargs == {"min_scramble_depth": None} and written.env_kwargs == {"min_scramble_depth": 1}
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["eval_episodes"] == 2


def test_eval_scores_a_checkpoint_on_another_setting_of_its_env(tmp_path, capsys):
    from torchrl_elm.agent_io import evaluate_checkpoint
    from torchrl_elm.cli import main

    train(load_config(env="torchrl_elm/SlidePuzzle-v0", model="elm", out=str(tmp_path / "run"),
                      overrides=[*CURRICULUM, *TINY]))
    own = evaluate_checkpoint(tmp_path / "run", episodes=4)
    assert own["env_kwargs"] == {"min_scramble_depth": None}
    assert main(["eval", "--checkpoint", str(tmp_path / "run"), "--episodes", "4",
                 "--env-kwarg", "scramble_depth=1", "--env-kwarg", "max_episode_steps=3"]) == 0
    one_move = json.loads(capsys.readouterr().out)
    assert one_move["env_kwargs"] == {"min_scramble_depth": None, "scramble_depth": 1, "max_episode_steps": 3}
    assert one_move["episode_length"] <= 3 < own["episode_length"]  # the envs were made with them
