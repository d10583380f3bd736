"""``collectors`` = K > 1: K worker processes collect each batch; the learner's β and ε reach them."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from tests.hostile.helpers import CARTPOLE, REPO, TINY, assert_one_line, run_cli
from torchrl_elm.collectors import make_collector
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.train import TrainingSession, train

SMALL = {"threads": 1, "progress": False, "logger": "none", "init_random_frames": 200, "encoder_fit_frames": 200,
         "frames_per_batch": 100, "eval_interval": 1000, "eval_episodes": 10}
"""CartPole with 32 ELM features: a few hundred frames already beat the random policy (a return of ~22)."""


def _cartpole(tmp_path, name: str, **values):
    return load_config(env="CartPole-v1", model="elm", out=str(tmp_path / name),
                       model_kwargs={"num_features": 32}, **{**SMALL, **values})


def test_two_collectors_train_from_the_cli_and_learn_like_one(tmp_path, capsys):
    sets = [f"--set={k}={str(v).lower()}" for k, v in SMALL.items()]
    code, out, err = run_cli(["train", *CARTPOLE, "--set=model_kwargs.num_features=32", *sets, "--frames", "1000",
                              "--collectors", "2", "--out", str(tmp_path / "k2")], capsys)
    assert code == 0, err
    two = json.loads((tmp_path / "k2" / "summary.json").read_text())
    one = train(_cartpole(tmp_path, "k1", frames=1000))
    assert (two["collectors"], one["collectors"]) == (2, 1)
    assert two["frames"] == one["frames"] == 1000  # 200 warm-up frames, then 8 batches of 2 × 50
    # The same budget learns about as much: with one collector this run scores ~70 (random play ~22),
    # and 10 evaluation episodes of two differently seeded runs spread by about ±20, so each must clear
    # twice the random policy's return and they must agree within a factor of two.
    for summary in (one, two):
        assert summary["eval_return_mean"] > 44, summary
    assert 0.5 < two["eval_return_mean"] / one["eval_return_mean"] < 2, (one, two)


@pytest.mark.parametrize("model", ["elm", "dqn"])
def test_the_workers_act_on_the_learners_current_weights_and_epsilon(tmp_path, model):
    """Every batch the workers collect is checked against the learner's policy at that moment: the
    actions of a batch collected at ε = 0 are exactly the greedy actions of the learner's current β
    (or network), and at ε = 1 about half of them are not. Stale workers would fail either way: a
    worker still at ε = 1 plays at random, one with an old β plays that β's greedy actions, and the
    test checks that β's greedy actions did change in between."""
    extra = {"batch_size": 32, "updates_per_batch": 16, "lr": 0.01} if model == "dqn" else {"model_kwargs": {"num_features": 32}}
    cfg = load_config(env="CartPole-v1", model=model, out=str(tmp_path / model), collectors=2, frames=1000,
                      eps_start=1.0, eps_end=0.0, eps_frames=300, **{**SMALL, **extra})
    session = TrainingSession(cfg)
    learner, agent = session.learner, session.learner.agent
    store, seen = learner.store, []

    def greedy(batch):
        with torch.no_grad():
            return agent.greedy(batch.select(agent.obs_key).clone())["action"].argmax(-1)

    def checked_store(batch):
        if session._run.collector is not None:  # a workers' batch (the warm-up's random frames are the main process's)
            actions = batch["action"].argmax(-1)
            seen.append((float(agent.exploration.eps), (greedy(batch) == actions).float().mean().item(), batch))
        return store(batch)

    learner.store = checked_store
    try:
        session.train()
    finally:
        session.close()
    assert all(tuple(batch.batch_size) == (2, 50) for *_, batch in seen)  # worker-major, 50 frames each
    eps, match, batches = zip(*seen, strict=True)
    assert eps[0] == 1.0 and match[0] < 0.8, match  # exploring at random: about half the actions are not greedy
    greedy_batches = [i for i, e in enumerate(eps) if e == 0.0]
    assert len(greedy_batches) >= 3 and all(match[i] == 1.0 for i in greedy_batches), (eps, match)
    # the final weights' greedy actions differ from those the workers played at ε = 0 in some earlier batch
    assert any((greedy(batches[i]) != batches[i]["action"].argmax(-1)).any() for i in greedy_batches[:-1])


@pytest.mark.parametrize("extra, message", [
    (["--collectors", "0"], "collectors must be >= 1, got 0"),
    (["--collectors", "3"], "frames_per_batch=40 must be a multiple of num_envs × collectors = 3"),
    (["--collectors", "2", "--num-envs", "3"], "frames_per_batch=40 must be a multiple of num_envs × collectors = 6"),
])
def test_bad_collectors_are_one_line(extra, message, tmp_path, capsys):
    code, _, err = run_cli(["train", *CARTPOLE, "--out", str(tmp_path / "run"), *TINY, *extra], capsys)
    assert code == 2
    assert_one_line(err, "error:", message)
    assert list(tmp_path.iterdir()) == []


def test_a_run_with_several_collectors_is_not_resumed(tmp_path):
    with pytest.raises(ConfigError, match="train --resume of a run with collectors=2 is not supported"):
        train(_cartpole(tmp_path, "k2", frames=1000, collectors=2), resume=True)


def _stat(pid: int) -> tuple[str, int] | None:
    """A process's state letter and parent pid, or None when it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return fields[0], int(fields[1])


def _alive(pid: int) -> bool:
    stat = _stat(pid)
    return stat is not None and stat[0] != "Z"


def _workers(parent: int) -> list[int]:
    """The live collector worker processes (``multiprocessing.spawn``) of ``parent``."""
    found = []
    for folder in Path("/proc").glob("[0-9]*"):
        stat = _stat(int(folder.name))
        try:
            spawned = b"spawn_main" in (folder / "cmdline").read_bytes()
        except OSError:
            continue
        if stat is not None and stat[1] == parent and spawned and _alive(int(folder.name)):
            found.append(int(folder.name))
    return found


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="finds the worker processes in /proc")
def test_ctrl_c_stops_a_run_with_collectors_and_its_workers(tmp_path):
    """Ctrl-C reaches the whole process group: the workers ignore it, the main process stops at the
    next batch boundary (keeping nothing: such a run has no checkpoint) and shuts them down."""
    sets = [f"--set={k}={str(v).lower()}" for k, v in SMALL.items()]
    proc = subprocess.Popen([sys.executable, "-m", "torchrl_elm", "train", *CARTPOLE, *sets, "--frames", "10000000",
                             "--collectors", "2", "--out", str(tmp_path / "run")], cwd=REPO, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while len(workers := _workers(proc.pid)) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)
        assert len(workers) == 2, proc.poll()
        time.sleep(2)  # collecting by now
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "torchrl-elm: interrupted: SIGINT received; nothing was kept"
    assert not any(_alive(worker) for worker in workers)


def test_the_collector_adds_no_transform_to_the_env(tmp_path):
    """The Q-value policies need no env transform (no recurrent state): registering TorchRL's
    would append an ``InitTracker`` to the training env and make it rebuild its specs."""
    session = TrainingSession(_cartpole(tmp_path, "plain", frames=400))
    env = session.env
    before = [type(t).__name__ for t in env.transform]
    session.learner.agent.encoder.fit_(torch.randn(16, 4))  # CartPole's 4 observations
    collector = make_collector(session.cfg, env, session.learner.agent.policy, frames_per_batch=100)
    try:
        batch = next(iter(collector))
    finally:
        collector.shutdown()
        session.close()
    assert [type(t).__name__ for t in env.transform] == before
    assert "is_init" not in batch.keys()
