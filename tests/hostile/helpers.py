"""What every hostile case checks: the exit code, one line on stderr, nothing written."""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

from torchrl_elm.cli import main

REPO = Path(__file__).resolve().parents[2]

BUDGET = ["--set", "progress=false", "--set", "frames=120", "--set", "frames_per_batch=40",
          "--set", "init_random_frames=40", "--set", "encoder_fit_frames=40", "--set", "eval_interval=80",
          "--set", "eval_episodes=2", "--set", "bellman_iterations=2"]
"""A training run of a second: 40 random frames, two 40-frame batches, two evaluations."""
TINY = [*BUDGET, "--set", "model_kwargs.num_features=16"]
""":data:`BUDGET` for the ``elm`` model, with 16 features."""

CARTPOLE = ["--env", "CartPole-v1", "--model", "elm", "--no-recipe"]  # the bare defaults, not the recipe
MAZE = ["--env", "torchrl_elm/Maze-v0", "--model", "elm", "--set", "env_kwargs.size=5", "--set", "image_size=16",
        "--no-recipe"]
TIMINGS = ("train_seconds", "solve_seconds", "seconds", "out")


def run_cli(argv: list[str], capsys) -> tuple[int, str, str]:
    """``main(argv)`` in-process: (exit code, stdout, stderr without TorchRL's INFO lines)."""
    code = main(argv)
    captured = capsys.readouterr()
    err = "\n".join(line for line in captured.err.splitlines() if "[torchrl][INFO]" not in line and line.strip())
    return code, captured.out, err


def assert_one_line(err: str, *needles: str) -> None:
    """stderr is one ``torchrl-elm:`` line holding every needle, and no traceback."""
    assert len(err.splitlines()) == 1, err
    assert err.startswith("torchrl-elm: ") and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, (needle, err)


def snapshot(folder: Path) -> dict[str, str]:
    """Every file and folder under ``folder`` with its content hash: equal snapshots, equal trees."""
    if not folder.exists():
        return {}
    out = {}
    for path in sorted(folder.rglob("*")):
        out[str(path.relative_to(folder))] = "dir" if path.is_dir() else hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def figures(folder: Path) -> dict:
    """A run folder's summary without its timings (what equal seeds must reproduce)."""
    summary = json.loads((folder / "summary.json").read_text())
    return {k: v for k, v in summary.items() if k not in TIMINGS}


def spy_on_evaluations(monkeypatch) -> list[tuple[int, ...]]:
    """The seeds of every evaluation a training run plays from now on (periodic ones, then the final one)."""
    from torchrl_elm import training_loop

    seen: list[tuple[int, ...]] = []
    real = training_loop._evaluate

    def spy(agent, env, seeds):
        seen.append(tuple(seeds))
        return real(agent, env, seeds)

    monkeypatch.setattr(training_loop, "_evaluate", spy)
    return seen


def siblings(folder: Path) -> list[str]:
    """What lies beside ``folder`` (staging folders, locks, journals) besides it."""
    return sorted(p.name for p in folder.parent.iterdir() if p.name != folder.name)


def spawn(argv: list[str], **kwargs) -> subprocess.Popen:
    """``python -m torchrl_elm ARGV`` as a subprocess with one thread, stdout/stderr piped."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "WANDB_MODE": "offline"}
    return subprocess.Popen([sys.executable, "-m", "torchrl_elm", *argv], cwd=REPO, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kwargs)


NOBODY = 65534


@contextlib.contextmanager
def shared_tmp() -> Iterator[Path]:
    """A world-accessible temporary folder (pytest's are 0700), for :func:`run_cli_unprivileged`."""
    path = Path(tempfile.mkdtemp(prefix="torchrl-elm-hostile-"))
    path.chmod(0o777)
    try:
        yield path
    finally:
        for sub in [path, *path.rglob("*")]:
            if sub.is_dir() and not sub.is_symlink():
                sub.chmod(0o777)
        shutil.rmtree(path, ignore_errors=True)


def run_cli_unprivileged(argv: list[str]) -> tuple[int, str]:
    """``main(argv)`` in a forked child that is not root (as root, it drops to uid ``nobody``), so
    file permissions hold. Returns (exit code, stderr without TorchRL's INFO lines).

    The modules the command needs must be imported already (run it once in the parent first):
    as ``nobody`` the child may not be able to read the Python installation.
    """
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns
        os.close(read)
        code = 1
        buffer = io.StringIO()
        try:
            if os.geteuid() == 0:
                os.setgroups([])
                os.setgid(NOBODY)
                os.setuid(NOBODY)
            with contextlib.redirect_stderr(buffer), contextlib.redirect_stdout(io.StringIO()):
                code = main(argv)
        except BaseException as exc:  # noqa: BLE001 (reported through the pipe)
            buffer.write(f"child raised {exc!r}")
        with os.fdopen(write, "w") as pipe:
            pipe.write(buffer.getvalue())
        os._exit(code)
    os.close(write)
    with os.fdopen(read) as pipe:
        err = pipe.read()
    _, status = os.waitpid(pid, 0)
    err = "\n".join(line for line in err.splitlines() if "[torchrl][INFO]" not in line and line.strip())
    return os.waitstatus_to_exitcode(status), err
