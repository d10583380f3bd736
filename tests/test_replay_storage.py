"""``replay_storage: memmap``: the same learning as in RAM, files where documented, resumable, bad folders refused."""

from __future__ import annotations

import gc
import signal
import tempfile
from pathlib import Path

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import TensorDictReplayBuffer

from tests.hostile.helpers import (
    CARTPOLE,
    TINY,
    assert_one_line,
    figures,
    run_cli,
    run_cli_unprivileged,
    shared_tmp,
)
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.errors import TrainingInterrupted
from torchrl_elm.replay_storage import make_storage
from torchrl_elm.train import resume, train
from torchrl_elm.training_loop import TrainingLoop

BUDGET = ["progress=false", "frames=200", "frames_per_batch=40", "init_random_frames=40", "encoder_fit_frames=40",
          "eval_interval=80", "eval_episodes=2", "bellman_iterations=2", "buffer_size=120"]
"""A second of CartPole whose 120-transition replay wraps (evictions go through the memmap files)."""
MODELS = {"elm": ["model_kwargs.num_features=16"],
          "dqn": ["batch_size=16", "updates_per_batch=2", "model_kwargs.hidden=[16]"]}


def _cfg(model: str, out, extra=(), **values):
    overrides = [*BUDGET, *MODELS[model], *extra]
    return load_config(env="CartPole-v1", model=model, out=str(out), overrides=overrides, **values)


def _memmap_files(folder) -> list:
    return sorted(folder.rglob("*.memmap"))


SCENARIOS = {
    "elm, Gram-tracked replay": ("elm", []),
    "elm, online solves on samples": ("elm", ["loss_mode=online", "solve_sample_size=16"]),
    "dqn": ("dqn", []),
}


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_memmap_replay_learns_what_the_in_memory_one_does(name, tmp_path, monkeypatch):
    model, extra = SCENARIOS[name]
    train(_cfg(model, tmp_path / "memory", extra))
    replay_dir, seen = tmp_path / "replays", []
    real = TrainingLoop._update

    def update(self):  # where the replay's files are while the run goes on
        real(self)
        seen.append((_memmap_files(replay_dir), _memmap_files(tmp_path / ".memmap.partial")))

    monkeypatch.setattr(TrainingLoop, "_update", update)
    train(_cfg(model, tmp_path / "memmap", extra, replay_storage="memmap", replay_dir=str(replay_dir)))
    assert figures(tmp_path / "memmap") == figures(tmp_path / "memory")
    files, in_staging = seen[-1]  # the staging folder (.memmap.partial) is the run in progress
    assert files and {f.relative_to(replay_dir).parts[0].startswith("torchrl_elm-replay-") for f in files} == {True}
    assert in_staging == [] and not _memmap_files(tmp_path / "memmap")
    gc.collect()  # the buffer is gone with the run: TorchRL removes its folder
    assert list(replay_dir.iterdir()) == []


def test_a_memmap_run_stopped_after_its_third_solve_resumes_to_the_same_summary(tmp_path, monkeypatch):
    values = {"replay_storage": "memmap", "replay_dir": str(tmp_path / "replays")}
    train(_cfg("elm", tmp_path / "ref", **values))
    real, calls = TrainingLoop._update, {"n": 0}

    def update(self):
        real(self)
        calls["n"] += 1
        if calls["n"] == 3:
            self.stop.signum = signal.SIGINT

    out = tmp_path / "run"
    with monkeypatch.context() as patch:
        patch.setattr(TrainingLoop, "_update", update)
        with pytest.raises(TrainingInterrupted):
            train(_cfg("elm", out, checkpoint_every=2, **values))
    resume(out)
    assert figures(out) == figures(tmp_path / "ref")


def test_replay_dir_needs_a_memmap_replay(tmp_path):
    with pytest.raises(ConfigError, match="replay_dir is for replay_storage 'memmap', got replay_storage 'memory'"):
        load_config(env="CartPole-v1", replay_dir=str(tmp_path))


def test_a_file_as_replay_dir_is_refused_before_anything_is_written(tmp_path, capsys):
    file = tmp_path / "notes.txt"
    file.write_text("mine")
    out = tmp_path / "run"
    argv = ["train", *CARTPOLE, "--out", str(out), *TINY, "--set", "replay_storage=memmap",
            "--set", f"replay_dir={file / 'replays'}"]
    code, _, err = run_cli(argv, capsys)
    assert code == 2
    assert_one_line(err, "replay_dir must be a folder", f"{file} is a file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"] and file.read_text() == "mine"


def test_a_read_only_replay_dir_is_refused_before_anything_is_written():
    with shared_tmp() as tmp:
        locked = tmp / "locked"
        locked.mkdir(mode=0o555)
        argv = ["train", *CARTPOLE, "--out", str(tmp / "run"), *TINY, "--set", "replay_storage=memmap",
                "--set", f"replay_dir={locked}"]
        code, err = run_cli_unprivileged(argv)
        assert sorted(p.name for p in tmp.iterdir()) == ["locked"] and list(locked.iterdir()) == []
    assert code == 2
    assert_one_line(err, "replay_dir must be writable", "is read-only")


def test_without_replay_dir_the_files_are_in_the_system_temp_folder():
    cfg = load_config(env="CartPole-v1", replay_storage="memmap", buffer_size=4)
    buffer = TensorDictReplayBuffer(storage=make_storage(cfg))
    buffer.extend(TensorDict(x=torch.arange(3.0), batch_size=[3]))
    folder = Path(buffer.storage[:3]["x"].filename).parent  # files, not anonymous memory (RAM)
    assert folder.parent == Path(tempfile.gettempdir()) and folder.name.startswith("torchrl_elm-replay-")
    del buffer
    gc.collect()
    assert not folder.exists()
