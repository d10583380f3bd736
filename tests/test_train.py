"""The training loop's stopping rule and its bookkeeping."""

from __future__ import annotations

import pytest

from tests.hostile.helpers import spy_on_evaluations
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.evaluation import eval_seeds, final_eval_seeds
from torchrl_elm.train import train

# Every evaluation "solves" (returns are >= 0 > threshold), one evaluation per 40-frame batch, the first
# right after the warm-up's solve at 40 frames.
TINY = ["env_kwargs.size=5", "image_size=16", "model_kwargs.num_features=32", "frames=400",
        "frames_per_batch=40", "init_random_frames=40", "encoder_fit_frames=40", "eval_interval=40",
        "eval_episodes=1", "bellman_iterations=1", "progress=false", "logger=none", "threshold=-1.0"]


@pytest.mark.parametrize("streak, stop_frames", [(1, 40), (3, 120)])
def test_stop_on_solve_waits_for_the_streak_but_times_the_first_pass(tmp_path, streak, stop_frames):
    cfg = load_config(env="torchrl_elm/Maze-v0", model="elm", out=str(tmp_path), stop_on_solve=True,
                      overrides=[*TINY, f"stop_streak={streak}"])
    summary = train(cfg)
    assert summary["frames"] == stop_frames
    assert summary["solve_frames"] == 40  # the first evaluation at or above the threshold
    assert summary["solve_seconds"] <= summary["train_seconds"]


def test_without_stop_on_solve_the_whole_budget_runs(tmp_path):
    summary = train(load_config(env="torchrl_elm/Maze-v0", model="elm", out=str(tmp_path), overrides=TINY))
    assert summary["frames"] == 400 and summary["solve_frames"] == 40


@pytest.mark.parametrize("fresh", [False, True])
def test_periodic_evaluations_replay_the_first_ones_seeds_or_play_fresh_ones(tmp_path, monkeypatch, fresh):
    seen = spy_on_evaluations(monkeypatch)
    train(load_config(env="torchrl_elm/Maze-v0", model="elm", out=str(tmp_path), seed=3,
                      overrides=[*TINY, "eval_episodes=2", f"eval_fresh_seeds={str(fresh).lower()}"]))
    *periodic, final = seen
    assert len(periodic) == 10 and periodic[0] == tuple(eval_seeds(3, 2))  # one per 40-frame batch
    assert final == tuple(final_eval_seeds(3, 2))
    played = set().union(*map(set, periodic))
    assert len(played) == (2 * len(periodic) if fresh else 2)  # fresh: no start played twice
    assert not played & set(final)


@pytest.mark.parametrize("evaluation", [-1, 50_000])
def test_an_evaluation_number_outside_the_runs_fresh_seeds_is_refused(evaluation):
    with pytest.raises(ValueError, match=rf"evaluation must be in \[0, 50000\) for 20 episodes, got {evaluation}"):
        eval_seeds(0, 20, evaluation=evaluation)


def test_stop_streak_must_be_positive():
    with pytest.raises(ConfigError, match="stop_streak must be >= 1, got 0"):
        load_config(env="torchrl_elm/Maze-v0", overrides=["stop_streak=0"])
