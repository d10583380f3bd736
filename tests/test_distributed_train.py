"""Data-parallel training: ``train`` under torchrun's environment (RANK, WORLD_SIZE, MASTER_ADDR/PORT).

The ranks are real processes on localhost: spawned workers that run :class:`TrainingSession`
(to read each rank's β), or ``python -m torchrl_elm train`` subprocesses with the variables
torchrun would set (to see the CLI's exit codes and messages). ``dist_timeout_s`` is small, so
a broken run fails in seconds instead of hanging.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
import torch.multiprocessing as mp

from tests.hostile.helpers import figures, run_cli
from torchrl_elm.agent_io import load_agent
from torchrl_elm.config import load_config, save_config

WORLD = 2
SMALL = {"env": "CartPole-v1", "model": "elm", "model_kwargs": {"num_features": 64}, "frames": 4000,
         "frames_per_batch": 500, "init_random_frames": 500, "encoder_fit_frames": 500, "eps_frames": 2000,
         "gamma": 0.99, "bellman_iterations": 20, "eval_interval": 2000, "eval_episodes": 10,
         "threads": 1, "progress": False, "logger": "none", "dist_timeout_s": 20.0}
ROOT = Path(__file__).resolve().parents[1]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rank_env(rank: int, world: int, port: int) -> dict[str, str]:
    return {"RANK": str(rank), "LOCAL_RANK": str(rank), "WORLD_SIZE": str(world),
            "MASTER_ADDR": "127.0.0.1", "MASTER_PORT": str(port), "OMP_NUM_THREADS": "1"}


def _worker(rank: int, world: int, port: int, out: str, dump: str) -> None:
    from torchrl_elm.train import TrainingSession

    if world > 1:
        os.environ.update(_rank_env(rank, world, port))
    session = TrainingSession(load_config(**SMALL, out=out))
    try:
        summary = session.train()
        torch.save({"beta": session.learner.agent.head.beta.clone(), "summary": summary}, Path(dump) / f"rank{rank}.pt")
    finally:
        session.close()


def _spawn_run(tmp: Path, world: int) -> list[dict]:
    dump = tmp / "dump"
    dump.mkdir()
    mp.spawn(_worker, args=(world, _free_port(), str(tmp / "runs" / "cartpole"), str(dump)), nprocs=world, join=True)
    return [torch.load(dump / f"rank{r}.pt") for r in range(world)]


@pytest.fixture(scope="module")
def two_ranks(tmp_path_factory) -> tuple[Path, list[dict]]:
    tmp = tmp_path_factory.mktemp("two_ranks")
    return tmp / "runs", _spawn_run(tmp, WORLD)


def test_two_ranks_write_one_run_folder_with_one_beta(two_ranks):
    runs, ranks = two_ranks
    assert sorted(p.name for p in runs.iterdir()) == ["cartpole"]  # no second folder, no staging left
    summary = json.loads((runs / "cartpole" / "summary.json").read_text())
    assert (summary["world_size"], summary["collectors"]) == (WORLD, 1)
    assert (summary["frames"], summary["frames_per_rank"]) == (SMALL["frames"], SMALL["frames"] // WORLD)
    assert all(r["summary"] == summary for r in ranks)  # every rank returns rank 0's summary
    _, parts = load_agent(runs / "cartpole")
    for r in ranks:  # the summed statistics give every rank the same β, the one rank 0 saved
        assert torch.equal(r["beta"], parts.head.beta)


def test_two_ranks_learn_as_well_as_one_rank_with_their_frames(two_ranks, tmp_path):
    """The issue's acceptance: 2 ranks of ``frames / 2`` each learn what one rank of ``frames`` does.

    ``frames`` counts all ranks' frames, so both runs train on 4000 transitions, with the same
    solves of the same batch sizes; they differ in which episodes were played (each rank has its
    own env seed) and in the encoder's standardisation (rank 0's 250 warm-up frames, not 500).
    The same return is too strict for RL on different episodes (one seed, 10 held-out episodes:
    here 87 for two ranks, 117 for one): both must reach three times a random policy's ~20 on
    CartPole, and each at least half of the other's.
    """
    _, ranks = two_ranks
    (one,) = _spawn_run(tmp_path, 1)
    assert one["summary"]["world_size"] == 1 and one["summary"]["frames"] == SMALL["frames"]
    two_return, one_return = ranks[0]["summary"]["eval_return_mean"], one["summary"]["eval_return_mean"]
    assert min(two_return, one_return) > 60
    assert min(two_return, one_return) >= 0.5 * max(two_return, one_return)


def _python_m(rank: int, port: int, *args: str, world: int = WORLD) -> subprocess.Popen:
    """``python -m torchrl_elm ARGS`` as rank ``rank`` of a torchrun launch of ``world`` (1: no torchrun)."""
    env = _rank_env(rank, world, port) if world > 1 else {"OMP_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-m", "torchrl_elm", *args], cwd=ROOT, env={**os.environ, **env},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _launch(world: int, *args: str) -> list[subprocess.Popen]:
    """``python -m torchrl_elm ARGS`` as every rank of a torchrun launch of ``world``."""
    port = _free_port()
    return [_python_m(r, port, *args, world=world) for r in range(world)]


def _cli(rank: int, port: int, out: Path, *extra: str) -> subprocess.Popen:
    sets = [f"--set={k}={v}" for k, v in {"threads": 1, "progress": "false", "logger": "none",
                                           "model_kwargs.num_features": 64, "init_random_frames": 200,
                                           "encoder_fit_frames": 200, "frames_per_batch": 200,
                                           "dist_timeout_s": 5}.items()]
    return _python_m(rank, port, "train", "--no-recipe", "--env", "CartPole-v1", "--model", "elm",
                     "--out", str(out), *sets, *extra)


def _all_refused(procs: list[subprocess.Popen], message: str) -> None:
    for proc in procs:
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 2, err
        assert err.strip().splitlines()[-1] == f"torchrl-elm: error: {message}"


def test_configs_that_differ_across_ranks_end_both_with_a_clear_error(tmp_path):
    port, out = _free_port(), tmp_path / "run"
    _all_refused([_cli(0, port, out, "--frames", "1000"),
                   _cli(1, port, out, "--frames", "2000", "--set", "model_kwargs.num_features=32")],
                  "the ranks' configs differ in frames, model_kwargs: every rank of a data-parallel run needs "
                  "rank 0's config (seed aside)")
    assert not out.exists()


def test_online_mode_and_a_one_process_run_are_refused_under_torchrun(tmp_path):
    port, out = _free_port(), tmp_path / "run"
    _all_refused([_cli(r, port, out, "--set", "loss_mode=online") for r in range(WORLD)],
                  "loss_mode='online' is not data-parallel: use loss_mode=fitted_q under torchrun")
    (tmp_path / ".run.partial").mkdir()  # a killed one-process run's staging folder: resumed by 2 ranks
    save_config(load_config(env="CartPole-v1", model="elm", threads=1, logger="none", dist_timeout_s=5.0),
                tmp_path / ".run.partial" / "config.yaml")
    _all_refused(_launch(WORLD, "train", "--resume", str(out)),
                  f"the unfinished run in {str(out)!r} has world_size=1, not 2: resume it with one process")


def test_a_killed_two_rank_run_resumes_to_the_uninterrupted_run(two_ranks, tmp_path, capsys):
    """SIGKILL of both ranks after a checkpoint, then ``--resume`` with 2 ranks: the β and the
    figures of :func:`two_ranks`' run of the same config (checkpoints change no number). The
    statistics each rank restores are its own to the bit, and gloo sums the same two numbers in
    the same order, so the equality is exact. A resume in one process is refused first (under
    torchrun with another world size: the test above, whose launches cost less than a third rank).
    """
    runs, ranks = two_ranks
    out, config = tmp_path / "run", tmp_path / "small.yaml"
    save_config(load_config(**SMALL, checkpoint_every=2), config)  # checkpoints at 1500, 2500, 3500 frames
    manifest = tmp_path / ".run.partial" / "ranks.json"
    procs = _launch(WORLD, "train", "--config", str(config), "--out", str(out))
    try:
        deadline = time.monotonic() + 90
        while not (manifest.is_file() and json.loads(manifest.read_text())["frames"]):
            assert all(p.poll() is None for p in procs) and time.monotonic() < deadline, procs[0].stderr.read()
            time.sleep(0.02)
    finally:
        for proc in procs:
            proc.kill()
            proc.communicate()
    assert not out.exists() and json.loads(manifest.read_text())["world_size"] == WORLD
    code, _, err = run_cli(["train", "--resume", str(out)], capsys)  # this process: no torchrun
    assert (code, err) == (2, f"torchrl-elm: error: the unfinished run in {str(out)!r} has world_size=2, not 1: "
                              "resume it with torchrun --nproc-per-node 2")
    for proc in _launch(WORLD, "train", "--resume", str(out)):
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, err
    assert figures(out) == figures(runs / "cartpole")
    assert torch.equal(load_agent(out)[1].head.beta, ranks[0]["beta"])
    assert sorted(p.name for p in out.iterdir()) == ["checkpoint.pt", "config.yaml", "summary.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "small.yaml"]  # no staging, shards or lock left


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGSTOP], ids=["killed", "stalled"])
def test_a_lost_rank_ends_the_other_within_the_timeout(tmp_path, how):
    """A killed rank closes its connections (gloo fails at once); a stalled one times the collective out."""
    port, out = _free_port(), tmp_path / "run"
    survivor, victim = _cli(0, port, out, "--frames", "10000000"), _cli(1, port, out, "--frames", "10000000")
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / ".run.partial").exists():  # rank 0 opens the run once both ranks agreed
            assert survivor.poll() is None and time.monotonic() < deadline, survivor.stderr.read()
            time.sleep(0.2)
        time.sleep(2)  # into the training loop
        victim.send_signal(how)
        lost = time.monotonic()
        _, err = survivor.communicate(timeout=5 + 25)
        assert time.monotonic() - lost < 5 + 10
    finally:
        victim.kill()
        victim.wait()
        survivor.kill()
    assert survivor.returncode == 1, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("torchrl-elm: error: the ") and "collective failed on rank 0" in last
    assert last.endswith("a rank probably died, or stalled past dist_timeout_s; see its log")
