"""Kill a training run at each of its file writes, in turn; check the run folder and ``--resume``.

Run as ``python -m tests.hostile.fault_runner WORKDIR LOGGER STRIDE`` (``test_kill_at_every_write.py``
does); prints one JSON object. Kill points are writes 1, 1 + STRIDE, 1 + 2·STRIDE, …. The parent imports everything once and forks one child per kill point,
so a child starts training at once. In the child, :class:`KillAtWrite` wraps every call that
writes under ``WORKDIR`` — ``open`` for writing, ``os.open`` with write flags, ``os.replace`` /
``rename`` / ``unlink`` / ``rmdir`` / ``mkdir`` / ``link`` / ``symlink`` and the folder exchange —
and sends itself SIGKILL just before the k-th one.

For every k: the target folder first holds a finished run F (plus a user file and an old W&B
run); a new run B into it is killed at write k. Right after the kill the target must be F
byte for byte, or (a kill after the swap) the complete B; then ``train --resume`` must finish B
with the summary of an uninterrupted B (timings aside), or say there is nothing to resume when
the kill came before B had written anything.
"""

from __future__ import annotations

import builtins
import contextlib
import hashlib
import io
import json
import os
import shutil
import signal
import sys
from pathlib import Path

TIMINGS = ("train_seconds", "solve_seconds", "seconds", "out")
BUDGET = ["--env", "CartPole-v1", "--model", "elm", "--set", "progress=false", "--set", "frames=160",
          "--set", "frames_per_batch=40", "--set", "init_random_frames=40", "--set", "encoder_fit_frames=40",
          "--set", "eval_interval=80", "--set", "eval_episodes=2", "--set", "bellman_iterations=2",
          "--set", "model_kwargs.num_features=16", "--set", "checkpoint_every=1"]


class KillAtWrite:
    """Counts the writes under ``root``; SIGKILLs the process just before write number ``at``."""

    def __init__(self, root: Path, at: int | None) -> None:
        self.root, self.at, self.count, self.ops = str(root), at, 0, []

    def _hit(self, op: str, path=None, dir_fd=None) -> None:
        if dir_fd is None and (path is None or not os.path.abspath(os.fsdecode(path)).startswith(self.root)):
            return
        self.count += 1
        self.ops.append(f"{op} {os.path.basename(os.fsdecode(path)) if path is not None else ''}")
        if self.count == self.at:
            os.kill(os.getpid(), signal.SIGKILL)

    def install(self) -> None:
        real_open, real_os_open = builtins.open, os.open
        write_flags = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_TRUNC | os.O_APPEND

        def open_(file, mode="r", *args, **kwargs):
            if isinstance(file, (str, bytes, os.PathLike)) and any(c in mode for c in "wax+"):
                self._hit("open", file)
            return real_open(file, mode, *args, **kwargs)

        def os_open(path, flags, *args, **kwargs):
            if flags & write_flags:
                self._hit("os.open", path, kwargs.get("dir_fd"))
            return real_os_open(path, flags, *args, **kwargs)

        builtins.open = io.open = open_
        os.open = os_open
        for name in ("replace", "rename", "unlink", "remove", "rmdir", "mkdir", "link", "symlink"):
            self._wrap(os, name)
        import torchrl_elm.run_folder

        self._wrap(torchrl_elm.run_folder, "exchange")

    def _wrap(self, module, name: str) -> None:
        real = getattr(module, name)

        def wrapped(path, *args, **kwargs):
            self._hit(name, path, kwargs.get("dir_fd"))
            return real(path, *args, **kwargs)

        setattr(module, name, wrapped)


def _in_child(function, *args) -> tuple[int, object]:
    """Runs ``function(*args)`` in a forked child; returns (exit code or -signal, JSON it printed)."""
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(read)
        code = 1
        try:
            with contextlib.redirect_stderr(io.StringIO()) as err, contextlib.redirect_stdout(io.StringIO()):
                code, result = function(*args)
            payload = json.dumps({"result": result, "stderr": err.getvalue()[-2000:]})
        except BaseException as exc:  # noqa: BLE001 — report anything to the parent
            payload = json.dumps({"result": None, "stderr": repr(exc)})
        with os.fdopen(write, "w") as pipe:
            pipe.write(payload)
        os._exit(code)
    os.close(write)
    with os.fdopen(read) as pipe:
        data = pipe.read()
    _, status = os.waitpid(pid, 0)
    code = -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
    return code, json.loads(data) if data else None


def _main_with(argv: list[str], root: Path, at: int | None = None):
    from torchrl_elm.cli import main

    injector = KillAtWrite(root, at)
    injector.install()
    code = main(argv)
    return code, {"writes": injector.count, "ops": injector.ops}


def _snapshot(folder: Path) -> dict[str, str]:
    if not folder.is_dir():
        return {}
    out = {}
    for path in sorted(folder.rglob("*")):
        rel = str(path.relative_to(folder))
        out[rel] = "link:" + os.readlink(path) if path.is_symlink() else (
            "dir" if path.is_dir() else hashlib.sha256(path.read_bytes()).hexdigest())
    return out


def _figures(folder: Path) -> dict | None:
    try:
        summary = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    return {k: v for k, v in summary.items() if k not in TIMINGS}


def run(workdir: Path, logger: str = "none", stride: int = 1) -> dict:
    work = workdir / "work"
    target, pristine, ref = work / "run", workdir / "pristine", workdir / "ref"
    budget = [*BUDGET, "--logger", logger]
    code, _ = _in_child(_main_with, ["train", *budget, "--seed", "1", "--out", str(pristine)], workdir)
    assert code == 0, f"the finished run F failed ({code})"
    (pristine / "greedy.gif").write_bytes(b"GIF89a user video")
    (pristine / "wandb" / "offline-run-old").mkdir(parents=True)
    (pristine / "wandb" / "offline-run-old" / "run-old.wandb").write_bytes(b":W&B old run")
    code, _ = _in_child(_main_with, ["train", *budget, "--out", str(ref)], workdir)
    assert code == 0, f"the reference run failed ({code})"
    expected, finished = _figures(ref), _snapshot(pristine)

    def reset() -> None:
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir(parents=True)
        shutil.copytree(pristine, target, symlinks=True)

    reset()
    code, counted = _in_child(_main_with, ["train", *budget, "--out", str(target)], work)
    assert code == 0, f"the counting run failed ({code})"
    writes, ops = counted["result"]["writes"], counted["result"]["ops"]
    cases = []
    for k in range(1, writes + 1, stride):
        reset()
        killed, _ = _in_child(_main_with, ["train", *budget, "--out", str(target)], work, k)
        now = _snapshot(target)
        state = ("intact" if now == finished else "replaced" if _figures(target) == expected else "BROKEN")
        resumed, out = _in_child(_main_with, ["train", "--resume", str(target)], work)
        final = _figures(target)
        left = sorted(p.name for p in work.iterdir() if p.name != "run")
        cases.append({
            "k": k, "op": ops[k - 1], "killed": killed == -signal.SIGKILL, "after_kill": state,
            "resume_code": resumed, "resume_said": (out or {}).get("stderr", "").strip().splitlines()[-1:],
            "final": ("matches" if final == expected else "F kept" if _snapshot(target) == finished else "WRONG"),
            "user_file_kept": (target / "greedy.gif").is_file() and (target / "wandb" / "offline-run-old").is_dir(),
            "left_over": left,
        })
    return {"writes": writes, "ops": ops, "cases": cases}


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import torch

    torch.set_num_threads(1)
    import torchrl_elm.cli  # noqa: F401  (everything imported once, before the forks)
    import torchrl_elm.train  # noqa: F401

    print(json.dumps(run(Path(sys.argv[1]).resolve(), sys.argv[2], int(sys.argv[3]))))
