"""One training run as a child process, with its wall time and peak resident memory.

Examples:
    >>> import sys, tempfile
    >>> log = Path(tempfile.mkdtemp()) / "out.log"
    >>> result = run_measured([sys.executable, "-c", "print('hi')"], cwd=Path("."), log_path=log)
    >>> result.exit_code, log.read_text(), result.peak_rss_mb > 0
    (0, 'hi\\n', True)
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""Environment of every child: one OpenMP / MKL thread (the configs' ``threads: 1`` sets torch's)."""


@dataclass(frozen=True)
class Measured:
    """What a finished child process cost.

    Args:
        exit_code: its exit status (negative: killed by that signal).
        wall_seconds: from start to exit, process start-up included.
        peak_rss_mb: its peak resident set size (``ru_maxrss``) in MiB.
    """

    exit_code: int
    wall_seconds: float
    peak_rss_mb: float


def train_command(config: Path, seed: int, run_dir: Path, overrides: Sequence[str] = ()) -> list[str]:
    """``python -m torchrl_elm train`` of recipe ``config`` for ``seed`` into ``run_dir``, no progress bar."""
    cmd = [sys.executable, "-m", "torchrl_elm", "train", "--config", str(config), "--seed", str(seed),
           "--out", str(run_dir), "--set", "progress=false"]
    for item in overrides:
        cmd += ["--set", item]
    return cmd


def resume_command(run_dir: Path) -> list[str]:
    """``python -m torchrl_elm train --resume run_dir``: continues a killed run with its own config."""
    return [sys.executable, "-m", "torchrl_elm", "train", "--resume", str(run_dir)]


def run_measured(cmd: Sequence[str], *, cwd: Path, log_path: Path) -> Measured:
    """Runs ``cmd`` with stdout and stderr into ``log_path``; waits with ``wait4`` for its rusage.

    Args:
        cmd: the command.
        cwd: its working directory.
        log_path: the log file (its folder is created).
    """
    log_path.parent.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, **ONE_THREAD}
    with open(log_path, "wb") as log:
        tic = time.perf_counter()
        proc = subprocess.Popen(list(cmd), cwd=cwd, stdout=log, stderr=subprocess.STDOUT, env=env)
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        except BaseException:
            proc.kill()
            proc.wait()
            raise
        wall = time.perf_counter() - tic
    proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen must not wait again
    per_mb = 1024 * 1024 if sys.platform == "darwin" else 1024  # ru_maxrss: bytes on macOS, KiB on Linux
    return Measured(proc.returncode, wall, usage.ru_maxrss / per_mb)
