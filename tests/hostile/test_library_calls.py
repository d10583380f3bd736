"""Library calls with hostile arguments, numerical failures, and bugs reported as bugs."""

from __future__ import annotations

import logging
import os
import shutil

import gymnasium as gym
import numpy as np
import pytest
import torch

from tests.hostile.helpers import CARTPOLE, TINY, assert_one_line, run_cli, siblings, snapshot
from torchrl_elm.cli import main
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.errors import NumericalFailure, RunFolderError
from torchrl_elm.folder_lock import FolderLock
from torchrl_elm.modules import LstsqHead
from torchrl_elm.pipeline import make_agent, make_env
from torchrl_elm.recording import record_episode
from torchrl_elm.run_folder import RunFolder
from torchrl_elm.train import train
from torchrl_elm.training_loop import TrainingLoop

DIVERGING = ["--set", "gamma=1", "--set", "ridge=1e-12", "--set", "bellman_iterations=200",
             "--set", "model_kwargs.num_features=64"]


def test_huge_but_finite_float32_features_are_not_called_nan():
    head = LstsqHead(in_features=3, out_features=1, ridge=1e-3)
    head.accumulate(torch.full((100, 3), 3e37), torch.ones(100, 1))  # their float32 sum overflows
    head.solve_()
    assert torch.isfinite(head.beta).all()


def test_nan_features_are_counted():
    head = LstsqHead(in_features=3, out_features=1)
    features = torch.zeros(4, 3)
    features[1, 2] = float("nan")
    with pytest.raises(ValueError, match=r"features contain NaN or inf \(1 of 12 entries\)"):
        head.accumulate(features, torch.ones(4, 1))


def test_features_too_large_even_for_float64():
    head = LstsqHead(in_features=3, out_features=1, stats_dtype=torch.float64)
    with pytest.raises(ValueError, match="features are too large to sum in float64"):
        head.accumulate(torch.full((4, 3), 1e308, dtype=torch.float64), torch.ones(4, 1, dtype=torch.float64))


def test_an_overflowing_gram_is_named_as_such():
    head = LstsqHead(in_features=3, out_features=1, stats_dtype=torch.float64)
    head.accumulate(torch.full((10, 3), 1e200, dtype=torch.float64), torch.ones(10, 1, dtype=torch.float64))
    with pytest.raises(ValueError, match="the Gram matrix overflowed torch.float64"):
        head.solve_()


def test_a_diverging_run_is_a_numerical_failure_naming_the_settings(tmp_path):
    cfg = load_config(env="CartPole-v1", model="elm", out=str(tmp_path / "run"),
                      overrides=[a for a in TINY + DIVERGING if a != "--set"])
    with pytest.raises(NumericalFailure) as info:
        train(cfg)
    message = str(info.value)
    assert "numerical failure at 40 frames" in message and "targets contain NaN or inf" in message
    assert "condition estimate" in message and "raise ridge (e.g. --set ridge=1e-10)" in message
    assert "(0 entries)" not in message


def test_the_cli_reports_divergence_as_internal_and_keeps_the_finished_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", *CARTPOLE, "--out", str(out), *TINY]) == 0
    before = snapshot(out)
    code, _, err = run_cli(["train", *CARTPOLE, "--out", str(out), *TINY, *DIVERGING], capsys)
    assert code == 1
    assert_one_line(err, "internal error (not a problem with your input): numerical failure",
                    "the finished run in --out is unchanged")
    assert snapshot(out) == before


def test_a_bug_mid_run_is_exit_1_with_its_traceback_and_the_checkpoint_kept(tmp_path, capsys, monkeypatch):
    def broken(self):
        raise AttributeError("'EvalSchedule' object has no attribute 'oops'")

    monkeypatch.setattr(TrainingLoop, "_evaluate_and_stop", broken)
    out = tmp_path / "run"
    code, _, err = run_cli(["train", *CARTPOLE, "--out", str(out), *TINY, "--set", "eval_interval=1000",
                            "--set", "checkpoint_every=1"], capsys)  # the only evaluation: at the end, 120 frames
    assert code == 1
    assert "Traceback" in err and "AttributeError" in err
    last = err.splitlines()[-1]
    assert "internal error (not a problem with your input): training failed at 120 frames: AttributeError" in last
    assert f"checkpoint at 80 frames kept: continue with torchrl-elm train --resume {out}" in last
    assert not out.exists() and siblings(out) == [".run.partial"]


def test_run_folder_check_is_a_value_error(tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(RunFolderError, match="is a file, not a folder") as info:
        RunFolder(tmp_path / "f").check()
    assert isinstance(info.value, ValueError)


def test_a_lock_file_left_by_a_dead_process_does_not_block(tmp_path):
    lock = tmp_path / ".run.lock"
    lock.write_text("999999999\n")  # no such process; flock died with it
    with FolderLock(lock) as held:
        assert held.held and lock.read_text() == f"{os.getpid()}\n"
    assert not lock.exists()


def test_resume_with_another_config_is_refused(tmp_path):
    out = tmp_path / "run"
    partial = tmp_path / ".run.partial"
    cfg = load_config(env="CartPole-v1", model="elm", out=str(out), overrides=[a for a in TINY if a != "--set"])
    assert main(["train", *CARTPOLE, "--out", str(out), *TINY]) == 0
    shutil.copytree(out, partial)
    (partial / "summary.json").unlink()
    other = load_config(env="CartPole-v1", model="elm", out=str(out), seed=5,
                        overrides=[a for a in TINY if a != "--set"])
    with pytest.raises(RunFolderError, match="has seed=0, not 5: resume it with its own config"):
        train(other, resume=True)
    assert cfg.seed == 0


def test_ridge_nan_in_the_library_is_a_value_error():
    with pytest.raises(ValueError, match="ridge must be a positive finite number, got nan"):
        LstsqHead(in_features=2, out_features=1, ridge=float("nan"))


def test_a_config_field_rejected_through_the_python_api():
    with pytest.raises(ConfigError, match="threshold must be a finite number or null, got inf"):
        load_config(threshold=float("inf"))


class _NoRender(gym.Env):
    observation_space = gym.spaces.Box(-1, 1, (2,), np.float32)
    action_space = gym.spaces.Discrete(2)

    def __init__(self, render_mode=None):
        self.render_mode = render_mode

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(2, np.float32), {}

    def step(self, action):
        return np.zeros(2, np.float32), 0.0, True, False, {}

    def render(self):
        raise RuntimeError("this env has no screen")


def test_recording_an_env_that_cannot_render_gives_no_frames_and_a_warning(caplog):
    if "NoRender-v0" not in gym.registry:
        gym.register("NoRender-v0", entry_point=_NoRender, max_episode_steps=5)
    cfg = load_config(env="NoRender-v0", model="elm", overrides=["model_kwargs.num_features=4", "standardize=false"])
    agent = make_agent(cfg, make_env(cfg, seed=0))
    with caplog.at_level(logging.WARNING, logger="torchrl_elm.recording"):
        assert record_episode(cfg, agent, seed=0) == []
    assert "no video: NoRender-v0 cannot render its episodes" in caplog.text
