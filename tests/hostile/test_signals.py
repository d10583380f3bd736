"""Signals and pipes, on real subprocesses: SIGINT and SIGKILL mid-run, a reader that goes away."""

from __future__ import annotations

import signal
import time

import torch

from tests.hostile.helpers import CARTPOLE, TINY, figures, siblings, spawn
from torchrl_elm.cli import main
from torchrl_elm.train import resume

LONG = [*CARTPOLE, "--set", "progress=false", "--set", "frames=1000000", "--set", "frames_per_batch=40",
        "--set", "init_random_frames=40", "--set", "encoder_fit_frames=40", "--set", "model_kwargs.num_features=16",
        "--set", "eval_interval=1000000"]
"""A run that would take hours: every test stops it."""

MEDIUM = [*CARTPOLE, "--set", "progress=false", "--set", "frames=800", "--set", "frames_per_batch=40",
          "--set", "init_random_frames=40", "--set", "encoder_fit_frames=40", "--set", "model_kwargs.num_features=16",
          "--set", "eval_interval=200", "--set", "eval_episodes=2", "--set", "checkpoint_every=3"]


def _wait_for(path, process, timeout=120.0) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, f"{path} never appeared"
        time.sleep(0.05)


def test_sigint_checkpoints_and_exits_cleanly(tmp_path):
    out = tmp_path / "run"
    process = spawn(["train", *LONG, "--out", str(out), "--set", "checkpoint_every=0"])
    _wait_for(tmp_path / ".run.partial" / "logs", process)
    time.sleep(0.5)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    lines = [line for line in stderr.splitlines() if "[torchrl][INFO]" not in line]
    assert process.returncode == 128 + signal.SIGINT, stderr
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert lines[0].startswith("torchrl-elm: interrupted: SIGINT received; checkpoint at ")
    assert lines[0].endswith(f"frames kept: continue with torchrl-elm train --resume {out}")
    payload = torch.load(tmp_path / ".run.partial" / "checkpoint.pt", weights_only=True)
    assert f"checkpoint at {payload['frames']} frames" in lines[0] and stdout == ""
    assert not out.exists() and siblings(out) == [".run.partial"]  # the lock is released


def test_sigkill_mid_run_then_resume_equals_the_uninterrupted_run(tmp_path):
    assert main(["train", *MEDIUM, "--out", str(tmp_path / "ref")]) == 0
    out = tmp_path / "run"
    process = spawn(["train", *MEDIUM, "--out", str(out)])
    _wait_for(tmp_path / ".run.partial" / "checkpoint.pt", process)
    process.kill()
    process.communicate(timeout=60)
    assert process.returncode == -signal.SIGKILL
    killed_at = torch.load(tmp_path / ".run.partial" / "checkpoint.pt", weights_only=True)["frames"]
    assert killed_at < 800 and not out.exists()
    resume(out)
    assert figures(out) == figures(tmp_path / "ref")
    assert siblings(out) == ["ref"]


def test_a_reader_that_goes_away_is_no_traceback(tmp_path):
    out = tmp_path / "run"
    assert main(["train", *CARTPOLE, "--out", str(out), *TINY]) == 0
    process = spawn(["eval", "--checkpoint", str(out)])
    process.stdout.close()  # `| head` that exits before the JSON arrives
    stderr = process.stderr.read()
    process.wait(timeout=120)
    assert process.returncode == 141, stderr
    assert "Traceback" not in stderr and "BrokenPipeError" not in stderr
