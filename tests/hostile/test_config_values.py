"""Every TrainConfig field given a hostile value: one line naming it, exit code 2, nothing written."""

from __future__ import annotations

import pytest

from tests.hostile.helpers import CARTPOLE, MAZE, TINY, assert_one_line, run_cli

CASES = [
    (["--threshold", "nan"], "threshold must be a finite number or null, got nan"),
    (["--threshold", "inf"], "threshold must be a finite number or null, got inf"),
    (["--threshold=-inf"], "threshold must be a finite number or null, got -inf"),
    (["--set", "threshold=.nan"], "threshold must be a finite number"),
    (["--set", "ridge=inf"], "ridge must be a finite number, got inf"),
    (["--set", "ridge=nan"], "ridge must be a finite number, got nan"),
    (["--set", "ridge=1e400"], "ridge must be a finite number, got inf"),
    (["--set", "ridge=0"], "ridge must be > 0, got 0.0"),
    (["--set", "gamma=nan"], "gamma must be a finite number, got nan"),
    (["--set", "gamma=1.5"], "gamma must be in [0, 1], got 1.5"),
    (["--set", "decay=0"], "decay must be in (0, 1], got 0.0"),
    (["--set", "eps_start=nan"], "eps_start must be a finite number, got nan"),
    (["--set", "eps_end=2"], "eps_end must be in [0, 1], got 2.0"),
    (["--seed", "-1"], "seed must be in [0, 2**32), got -1"),
    (["--seed", "18446744073709551616"], "seed must be in [0, 2**32)"),
    (["--set", "seed=1.5"], "seed must be an integer, got 1.5"),
    (["--set", "frames=0"], "frames must be >= 1, got 0"),
    (["--set", "frames=true"], "frames must be an integer, got True"),
    (["--set", "frames=1e9"], "frames must be an integer, got '1e9'"),
    (["--set", "frames_per_batch=0"], "frames_per_batch must be >= 1, got 0"),
    (["--num-envs", "3"], "frames_per_batch=40 must be a multiple of num_envs=3"),
    (["--set", "image_size=0"], "image_size must be >= 1, got 0"),
    (["--set", "eval_episodes=-1"], "eval_episodes must be >= 1, got -1"),
    (["--set", "buffer_size=10"], "buffer_size=10 cannot hold one batch of 40 transitions"),
    (["--set", "checkpoint_every=-1"], "checkpoint_every must be >= 0, got -1"),
    (["--set", "discretize=1"], "discretize must be >= 2 bins, got 1"),
    (["--set", "threads=0"], "threads must be >= 1, got 0"),
    (["--set", "loss_mode=sgd"], "loss_mode must be one of ['fitted_q', 'online'], got 'sgd'"),
    (["--set", "logger=mlflow"], "logger must be one of ['csv', 'tensorboard', 'wandb', 'none'], got 'mlflow'"),
    (["--set", "device=tpu"], "device must be one of ['cpu', 'cuda'], got 'tpu'"),
    (["--set", "model_kwargs=5"], "model_kwargs must be a mapping, got 5"),
    (["--set", "env_kwargs={1: 2}"], "env_kwargs keys must be strings, got 1"),
    (["--set", "bogus=1"], "unknown config key 'bogus'"),
    (["--set", "gama=0.9"], "unknown config key 'gama' (did you mean 'gamma'?)"),
    (["--set", "frames"], "--set expects KEY=VALUE, got 'frames'"),
    (["--set", "frames.x=1"], "frames is not a mapping; cannot set 'frames.x'"),
    (["--set", "stop_streak=0"], "stop_streak must be >= 1, got 0"),
    (["--set", "eval_fresh_seeds=maybe"], "eval_fresh_seeds must be true or false, got 'maybe'"),
    (["--set", "standardize=maybe"], "standardize must be true or false or null, got 'maybe'"),
    (["--set", "solve_sample_size=0"], "solve_sample_size must be >= 1, got 0"),
    (["--set", "bellman_iterations=0"], "bellman_iterations must be >= 1, got 0"),
    (["--set", "frame_stack=0"], "frame_stack must be >= 1, got 0"),
    (["--set", "n_steps=0"], "n_steps must be >= 1, got 0"),
    (["--set", "advantage_learning=1"], "advantage_learning must be in [0, 1), got 1.0"),
    (["--set", "double_dqn=true"], "double_dqn is for model 'dqn', got it with model 'elm'"),
    (["--model", "dqn", "--set", "advantage_learning=0.5"], "advantage_learning=0.5 is for the ELM models, got model 'dqn'"),
    (["--set", "n_steps=41"], "n_steps=41 must be <= the steps each env takes per batch (frames_per_batch / 1 = 40)"),
    (["--set", "init_random_frames=5000"], "frames=120 leaves no frames after the 5000 warm-up frames"),
    (["--set", "model_kwargs.num_features=0"], "num_features must be a positive int, got 0"),
    (["--set", "model_kwargs.activation=nope"], "unknown activation 'nope'"),
    (["--set", "model_kwargs.bogus=1"], "bad model_kwargs for model 'elm'"),
]


@pytest.mark.parametrize("extra, message", CASES, ids=[" ".join(c[0]) for c in CASES])
def test_a_bad_value_is_one_line_exit_2_and_writes_nothing(extra, message, tmp_path, capsys):
    out = tmp_path / "run"
    code, stdout, err = run_cli(["train", *CARTPOLE, "--out", str(out), *TINY, *extra], capsys)
    assert code == 2
    assert_one_line(err, "error:", message)
    assert stdout == ""
    assert list(tmp_path.iterdir()) == []  # no run folder, no staging folder, no lock


def test_an_image_only_model_on_a_vector_env_is_rejected(tmp_path, capsys):
    code, _, err = run_cli(["train", "--env", "CartPole-v1", "--model", "lrf", "--out", str(tmp_path / "r"), *TINY],
                           capsys)
    assert code == 2
    assert_one_line(err, "model 'lrf' needs image observations")
    assert list(tmp_path.iterdir()) == []


def test_an_unknown_model_is_an_argparse_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        run_cli(["train", *MAZE[:2], "--model", "transformer", "--out", str(tmp_path / "r")], capsys)
    assert info.value.code == 2
    assert list(tmp_path.iterdir()) == []
