"""Corrupt, foreign and hostile checkpoint and weight files: named as such, one line, exit code 2."""

from __future__ import annotations

import os
import pickle
import random

import pytest
import torch

from tests.hostile.helpers import BUDGET, CARTPOLE, MAZE, TINY, assert_one_line, run_cli
from torchrl_elm.checkpoint import load_checkpoint
from torchrl_elm.cli import main
from torchrl_elm.errors import CheckpointError


class _Exploit:
    """Unpickling this runs a shell command (what ``weights_only=False`` would allow)."""

    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


@pytest.fixture(scope="module")
def good_checkpoint(tmp_path_factory):
    out = tmp_path_factory.mktemp("good") / "run"
    assert main(["train", *CARTPOLE, "--out", str(out), *TINY]) == 0
    return out / "checkpoint.pt"


def _write(kind: str, path, good) -> None:
    data = good.read_bytes()
    if kind == "empty":
        path.write_bytes(b"")
    elif kind == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif kind == "one_byte_short":
        path.write_bytes(data[:-1])
    elif kind == "random_bytes":  # seeded: about 1 in 10 random inputs read as a corrupt zip or pickle instead
        path.write_bytes(random.Random(0).randbytes(4096))
    elif kind == "text":
        path.write_text("this is not a checkpoint\n")
    elif kind == "a_list":
        torch.save([1, 2, 3], path)
    elif kind == "missing_keys":
        torch.save({"config": {}, "weights": torch.ones(2)}, path)
    elif kind == "exploit":
        torch.save({"config": _Exploit(str(path) + ".pwned"), "loss": {}, "exploration": {}}, path)
    elif kind == "raw_pickle":
        path.write_bytes(pickle.dumps({"config": {}, "loss": {}, "exploration": {}}))
    elif kind == "bad_config":
        payload = torch.load(good, weights_only=True)
        torch.save({**payload, "config": {**payload["config"], "ridge": -1.0}}, path)
    elif kind == "wrong_shapes":
        payload = torch.load(good, weights_only=True)
        torch.save({**payload, "config": {**payload["config"], "model_kwargs": {"num_features": 8}}}, path)


KINDS = [
    ("empty", "is empty, not a torchrl_elm checkpoint"),
    ("truncated", "is truncated or corrupt, not a readable checkpoint"),
    ("one_byte_short", "is truncated or corrupt, not a readable checkpoint"),
    ("random_bytes", "is not a torchrl_elm checkpoint"),
    ("text", "not a readable checkpoint"),
    ("a_list", "is not a torchrl_elm checkpoint (it holds a list)"),
    ("missing_keys", "is not a torchrl_elm checkpoint (missing 'loss')"),
    ("exploit", "is not a torchrl_elm checkpoint (not a torch.save file of tensors and plain values)"),
    ("raw_pickle", "is not a torchrl_elm checkpoint"),
    ("bad_config", "holds an invalid config: ridge must be > 0"),
    ("wrong_shapes", "does not match the agent its config builds"),
]


@pytest.mark.parametrize("kind, message", KINDS, ids=[k[0] for k in KINDS])
def test_eval_of_a_bad_checkpoint_is_one_line_exit_2(kind, message, good_checkpoint, tmp_path, capsys):
    path = tmp_path / "checkpoint.pt"
    _write(kind, path, good_checkpoint)
    code, out, err = run_cli(["eval", "--checkpoint", str(path)], capsys)
    assert code == 2 and out == ""
    assert_one_line(err, str(path), message)
    assert not (tmp_path / "checkpoint.pt.pwned").exists()


def test_any_random_bytes_are_a_checkpoint_error_naming_the_file(tmp_path):
    path = tmp_path / "checkpoint.pt"
    messages = set()
    for seed in range(100):
        path.write_bytes(random.Random(seed).randbytes(4096))
        with pytest.raises(CheckpointError) as info:
            load_checkpoint(path)
        assert str(path) in str(info.value)
        messages.add(str(info.value).split("' ", 1)[1].split(" (")[0])
    assert messages == {"is not a torchrl_elm checkpoint", "is truncated or corrupt, not a readable checkpoint"}


def test_load_checkpoint_raises_a_value_error_subclass(tmp_path):
    (tmp_path / "x.pt").write_bytes(b"\x80\x04")
    with pytest.raises(CheckpointError) as info:
        load_checkpoint(tmp_path / "x.pt")
    assert isinstance(info.value, ValueError)


def test_eval_of_a_folder_without_a_checkpoint(tmp_path, capsys):
    code, _, err = run_cli(["eval", "--checkpoint", str(tmp_path)], capsys)
    assert code == 2
    assert_one_line(err, "no checkpoint at")


def test_eval_with_zero_episodes(good_checkpoint, capsys):
    code, _, err = run_cli(["eval", "--checkpoint", str(good_checkpoint), "--episodes", "0"], capsys)
    assert code == 2
    assert_one_line(err, "--episodes must be >= 1, got 0")


@pytest.mark.parametrize("item, message", [
    ("bogus=1", "bad eval_env_kwargs {'bogus': 1} for 'CartPole-v1'"),
    ("bogus", "an env kwarg must be KEY=VALUE, got 'bogus'"),
    ("=1", "an env kwarg must be KEY=VALUE, got '=1'"),
])
def test_eval_on_env_kwargs_the_env_refuses(item, message, good_checkpoint, capsys):
    code, out, err = run_cli(["eval", "--checkpoint", str(good_checkpoint), "--env-kwarg", item], capsys)
    assert code == 2 and not out
    assert_one_line(err, message)


@pytest.mark.parametrize("content, message", [
    (random.Random(1).randbytes(2048), "is not a ConvTrunk weights file (not a readable torch.save file of tensors"),
    (b"", "is not a ConvTrunk weights file"),
    (None, "is not a ConvTrunk weights file (it holds a list, not a state_dict)"),
])
def test_a_chelm_trunk_file_that_is_not_weights(content, message, tmp_path, capsys):
    trunk = tmp_path / "trunk.pt"
    if content is None:
        torch.save([torch.ones(1)], trunk)
    else:
        trunk.write_bytes(content)
    out = tmp_path / "run"
    code, _, err = run_cli(["train", *MAZE[:2], "--model", "chelm", *MAZE[4:], "--out", str(out), *BUDGET,
                            "--set", f"model_kwargs.trunk={trunk}"], capsys)
    assert code == 2
    assert_one_line(err, str(trunk), message)
    assert not out.exists()
