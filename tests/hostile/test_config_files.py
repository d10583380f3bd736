"""Hostile ``--config`` files and ``--set`` values: safe YAML only, bounded, one line each."""

from __future__ import annotations

import time

import pytest

from tests.hostile.helpers import (
    CARTPOLE,
    TINY,
    assert_one_line,
    run_cli,
    run_cli_unprivileged,
    shared_tmp,
)
from torchrl_elm.config import ConfigError, TrainConfig, load_config
from torchrl_elm.safe_yaml import MAX_BYTES

ALIAS_BOMB = "".join(
    ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n']
    + [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 8)]
)
"""Under 500 bytes; expanded, 9⁸ ≈ 43 million strings."""


def _train_with(path, tmp_path, capsys):
    return run_cli(["train", *CARTPOLE, "--config", str(path), "--out", str(tmp_path / "run"), *TINY], capsys)


FILES = [
    ("alias_bomb", ALIAS_BOMB.encode(), "YAML aliases (*a0) are not allowed"),
    ("deep", b"[" * 5000, "YAML nested deeper than 32 levels"),
    ("huge", b"# " + b"x" * MAX_BYTES, f"is larger than {MAX_BYTES} bytes"),
    ("binary", bytes(range(256)) * 8, "is not UTF-8 text"),
    ("a_list", b"- 1\n- 2\n", "must hold a mapping, got list"),
    ("python_tag", b"frames: !!python/object/apply:os.system ['touch pwned']\n", "is not valid YAML"),
    ("int_keys", b"1: 2\n", "config keys must be strings, got 1"),
    ("bad_syntax", b"frames: [1, 2\n", "is not valid YAML"),
]


@pytest.mark.parametrize("name, content, message", FILES, ids=[f[0] for f in FILES])
def test_a_hostile_config_file_is_one_line_and_quick(name, content, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / f"{name}.yaml"
    path.write_bytes(content)
    tic = time.perf_counter()
    code, _, err = _train_with(path, tmp_path, capsys)
    assert time.perf_counter() - tic < 10
    assert code == 2
    assert_one_line(err, message)
    assert not (tmp_path / "run").exists() and not (tmp_path / "pwned").exists()


def test_a_config_path_that_is_a_folder(tmp_path, capsys):
    code, _, err = _train_with(tmp_path, tmp_path, capsys)
    assert code == 2
    assert_one_line(err, "config file not found")


def test_an_unreadable_config_file():
    with shared_tmp() as tmp:
        path = tmp / "secret.yaml"
        path.write_text("frames: 100\n")
        path.chmod(0)
        code, err = run_cli_unprivileged(["train", *CARTPOLE, "--config", str(path), "--out", str(tmp / "run")])
    assert code == 2
    assert_one_line(err, "cannot read config file", "Permission denied")


def test_an_empty_config_file_is_the_defaults(tmp_path):
    path = tmp_path / "empty.yaml"
    path.write_text("")
    assert load_config(path) == TrainConfig()


@pytest.mark.parametrize("item, message", [
    ("env_kwargs=*x", "cannot parse the value of 'env_kwargs'"),
    ("env_kwargs=&a [1, *a]", "cannot parse the value of 'env_kwargs'"),
    ("ridge=" + "[" * 100, "YAML nested deeper than 32 levels"),
])
def test_a_hostile_set_value(item, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("*", r"\*")):
        load_config(overrides=[item])
