"""A run stopped at any batch boundary and resumed ends with the summary of a run never stopped."""

from __future__ import annotations

import signal

import pytest
import torch

from tests.hostile.helpers import figures, siblings, spy_on_evaluations
from torchrl_elm.config import load_config
from torchrl_elm.errors import TrainingFailed, TrainingInterrupted
from torchrl_elm.train import resume, train
from torchrl_elm.training_loop import TrainingLoop

TINY = ["progress=false", "frames=200", "frames_per_batch=40", "init_random_frames=40", "encoder_fit_frames=40",
        "eval_interval=80", "eval_episodes=2", "bellman_iterations=2"]
ELM_FEATURES = ["model_kwargs.num_features=16"]
MAZE = ["env_kwargs.size=5", "image_size=16"]

SCENARIOS = {
    "cartpole, Gram-tracked replay that wraps after the resume": ("CartPole-v1", "elm", ["buffer_size=120"]),
    "maze, 2 envs stepped together, H-ELM": ("torchrl_elm/Maze-v0", "helm",
                                             [*MAZE, "num_envs=2", "model_kwargs.hidden_sizes=[8]"]),
    "cartpole, online solves on samples of a wrapped ring buffer": (
        "CartPole-v1", "elm", ["loss_mode=online", "solve_sample_size=16", "buffer_size=60"]),
    "cartpole, 3 stacked frames": ("CartPole-v1", "elm", ["frame_stack=3", "eps_frames=100"]),
    "maze, 3-step returns on 2 envs stepped together": ("torchrl_elm/Maze-v0", "elm",
                                                       [*MAZE, "num_envs=2", "n_steps=3"]),
    "cartpole, DQN: Adam's moments and the hard target updater's count": (
        "CartPole-v1", "dqn", ["batch_size=16", "updates_per_batch=3", "target_update_interval=4",
                               "model_kwargs.hidden=[16]"]),
    "maze, DQN's CNN on 2 envs stepped together, soft target updates": (
        "torchrl_elm/Maze-v0", "dqn", [*MAZE, "num_envs=2", "batch_size=8", "updates_per_batch=2", "target_tau=0.1",
                                       "model_kwargs.channels=[4]", "model_kwargs.kernel_sizes=[3]",
                                       "model_kwargs.strides=[2]", "model_kwargs.hidden=[8]"]),
}


def _cfg(env, model, extra, out, **values):
    features = [] if model == "dqn" else ELM_FEATURES
    return load_config(env=env, model=model, out=str(out), overrides=[*TINY, *features, *extra], **values)


def _stop_after_solve(monkeypatch, n: int, how: str) -> None:
    """Stops the run after its n-th solve: a SIGINT request, or an exception (a crash)."""
    real = TrainingLoop._update
    calls = {"n": 0}

    def solve(self):
        real(self)
        calls["n"] += 1
        if calls["n"] == n:
            if how == "signal":
                self.stop.signum = signal.SIGINT
            else:
                raise RuntimeError("power cut")

    monkeypatch.setattr(TrainingLoop, "_update", solve)


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_stopped_and_resumed_equals_uninterrupted(name, tmp_path, monkeypatch):
    env, model, extra = SCENARIOS[name]
    expected = figures(tmp_path / "ref") if train(_cfg(env, model, extra, tmp_path / "ref")) else None
    out = tmp_path / "run"
    how = "signal" if "Gram" in name or "stacked" in name else "crash"
    with monkeypatch.context() as patch:
        _stop_after_solve(patch, 3 if how == "signal" else 4, how)  # solve 1 is the warm-up's, at 40 frames
        with pytest.raises(TrainingInterrupted if how == "signal" else TrainingFailed) as info:
            train(_cfg(env, model, extra, out, checkpoint_every=2))  # checkpoints at 120 frames (and 200)
    assert info.value.resume_dir == str(out) and not out.exists()
    assert info.value.checkpoint_frames == 120
    payload = torch.load(tmp_path / ".run.partial" / "checkpoint.pt", weights_only=True)
    assert payload["frames"] == info.value.checkpoint_frames and payload["resume"]["collector"]["envs"].dtype == torch.uint8
    summary = resume(out)
    assert figures(out) == expected and summary["out"] == str(out)
    assert siblings(out) == ["ref"]


def test_a_resumed_run_plays_the_fresh_evaluation_seeds_the_uninterrupted_run_plays(tmp_path, monkeypatch):
    extra = [*MAZE, "eval_fresh_seeds=true"]
    with monkeypatch.context() as patch:
        uninterrupted = spy_on_evaluations(patch)
        train(_cfg("torchrl_elm/Maze-v0", "elm", extra, tmp_path / "ref"))
    with monkeypatch.context() as patch:
        _stop_after_solve(patch, 3, "signal")
        with pytest.raises(TrainingInterrupted):
            train(_cfg("torchrl_elm/Maze-v0", "elm", extra, tmp_path / "run", checkpoint_every=2))
    resumed = spy_on_evaluations(monkeypatch)
    resume(tmp_path / "run")
    assert len(resumed) == 3 and resumed == uninterrupted[-3:]  # the evaluations at 160 and 200 frames, the final
    assert len(set(uninterrupted)) == len(uninterrupted)


def test_resumed_csv_logs_equal_the_uninterrupted_ones(tmp_path, monkeypatch):
    train(_cfg("CartPole-v1", "elm", ["logger=csv"], tmp_path / "ref"))
    with monkeypatch.context() as patch:
        _stop_after_solve(patch, 3, "signal")
        with pytest.raises(TrainingInterrupted):
            train(_cfg("CartPole-v1", "elm", ["logger=csv"], tmp_path / "run"))
    resume(tmp_path / "run")

    def scalars(run):  # all but the wall-clock series (time/*, eval/seconds)
        folder = tmp_path / run / "logs" / run / "scalars"
        return {str(p.relative_to(folder)): p.read_text() for p in folder.rglob("*.csv")
                if p.parent.name != "time" and p.relative_to(folder).as_posix() != "eval/seconds.csv"}

    assert scalars("run") == scalars("ref") and len(scalars("ref")) >= 10


def test_a_run_killed_before_its_first_checkpoint_restarts(tmp_path, monkeypatch):
    expected = figures(tmp_path / "ref") if train(_cfg("CartPole-v1", "elm", [], tmp_path / "ref")) else None
    with monkeypatch.context() as patch:
        _stop_after_solve(patch, 1, "crash")  # the warm-up solve: before any checkpoint
        with pytest.raises(TrainingFailed) as info:
            train(_cfg("CartPole-v1", "elm", [], tmp_path / "run"))
    assert info.value.checkpoint_frames is None and info.value.resume_dir == str(tmp_path / "run")
    resume(tmp_path / "run")
    assert figures(tmp_path / "run") == expected


def test_a_run_stopped_while_finishing_only_commits(tmp_path, monkeypatch):
    import torchrl_elm.run_folder as run_folder

    real = run_folder.write_text_atomic

    def no_summary(path, text):
        if path.name == "summary.json":
            raise OSError(28, "No space left on device")
        return real(path, text)

    with monkeypatch.context() as patch:
        patch.setattr(run_folder, "write_text_atomic", no_summary)
        with pytest.raises(TrainingFailed, match="No space left on device"):
            train(_cfg("CartPole-v1", "elm", [], tmp_path / "run"))
    calls = []
    monkeypatch.setattr(TrainingLoop, "_warm_up", lambda self: calls.append("trained again"))
    summary = resume(tmp_path / "run")
    assert calls == [] and summary["frames"] == 200 and figures(tmp_path / "run")["frames"] == 200
    assert siblings(tmp_path / "run") == []


def test_a_resumed_tensorboard_run_purges_the_events_after_its_checkpoint(tmp_path, monkeypatch):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    def scalars(run, tag="train/td_error_rmse"):
        events = EventAccumulator(str(tmp_path / run / "logs" / run), size_guidance={"scalars": 0})
        events.Reload()
        return [(e.step, round(e.value, 6)) for e in events.Scalars(tag)]

    train(_cfg("CartPole-v1", "elm", ["logger=tensorboard"], tmp_path / "ref"))
    with monkeypatch.context() as patch:
        _stop_after_solve(patch, 5, "crash")  # logged 160 frames, checkpointed at 120, crashed at 200
        with pytest.raises(TrainingFailed):
            train(_cfg("CartPole-v1", "elm", ["logger=tensorboard"], tmp_path / "run", checkpoint_every=2))
    resume(tmp_path / "run")
    assert scalars("run") == scalars("ref") and [step for step, _ in scalars("ref")] == [40, 80, 120, 160, 200]
