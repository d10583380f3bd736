"""Two runs into one folder: the second gets a clear error and the first is not disturbed."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import torch

from tests.hostile.helpers import (
    CARTPOLE,
    TINY,
    assert_one_line,
    run_cli,
    siblings,
    snapshot,
    spawn,
)
from tests.hostile.test_signals import LONG, _wait_for

HOLD_LOCK = "import fcntl, os, sys, time; fd = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT); " \
            "fcntl.flock(fd, fcntl.LOCK_EX); os.write(fd, b'%d' % os.getpid()); print('held', flush=True); time.sleep(60)"


def test_a_folder_locked_by_another_process_is_refused(tmp_path, capsys):
    holder = subprocess.Popen([sys.executable, "-c", HOLD_LOCK, str(tmp_path / ".run.lock")], stdout=subprocess.PIPE,
                              text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        code, _, err = run_cli(["train", *CARTPOLE, "--out", str(tmp_path / "run"), *TINY], capsys)
    finally:
        holder.kill()
        holder.wait()
    assert code == 2
    assert_one_line(err, f"run folder '{tmp_path / 'run'}' is held by another process (pid {holder.pid})")
    assert siblings(tmp_path / "run") == [".run.lock"]  # nothing else was written


def test_a_second_training_and_a_resume_into_a_busy_folder_then_sigterm(tmp_path, capsys):
    out = tmp_path / "run"
    first = spawn(["train", *LONG, "--out", str(out), "--set", "checkpoint_every=2"])
    try:
        _wait_for(tmp_path / ".run.partial" / "checkpoint.pt", first)
        for argv in (["train", *CARTPOLE, "--out", str(out), *TINY], ["train", "--resume", str(out)]):
            code, _, err = run_cli(argv, capsys)
            assert code == 2
            assert_one_line(err, f"is held by another process (pid {first.pid})")
        assert first.poll() is None  # the first run goes on
        time.sleep(0.3)
        first.send_signal(signal.SIGTERM)
        _, stderr = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode == 128 + signal.SIGTERM, stderr
    assert "torchrl-elm: interrupted: SIGTERM received; checkpoint at" in stderr and "Traceback" not in stderr
    frames = torch.load(tmp_path / ".run.partial" / "checkpoint.pt", weights_only=True)["frames"]
    assert f"checkpoint at {frames} frames kept" in stderr
    assert siblings(out) == [".run.partial"] and snapshot(out) == {}
