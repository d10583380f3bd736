"""Env ids and env kwargs the env rejects: one line naming the problem, exit code 2, nothing written."""

from __future__ import annotations

import pytest

from tests.hostile.helpers import TINY, assert_one_line, run_cli

MAZE_ID = ["--env", "torchrl_elm/Maze-v0", "--model", "elm", "--set", "image_size=16"]

CASES = [
    (["--env", "CartPole-v1", "--model", "elm", "--set", "env_kwargs.bogus=1"],
     "bad env_kwargs {'bogus': 1} for 'CartPole-v1'"),
    ([*MAZE_ID, "--set", "env_kwargs.size=2"], "size must be in [5, 15], got 2"),
    (["--env", "CartPole-v1", "--model", "elm", "--set", "eval_env_kwargs.bogus=1"],
     "bad eval_env_kwargs {'bogus': 1} for 'CartPole-v1' (its evaluation envs are made with {'bogus': 1})"),
    ([*MAZE_ID, "--set", "eval_env_kwargs.size=2"], "size must be in [5, 15], got 2"),
    ([*MAZE_ID, "--set", "eval_env_kwargs=[5]"], "eval_env_kwargs must be a mapping, got [5]"),
    ([*MAZE_ID, "--set", "env_kwargs.size=abc"], "size must be an int, got 'abc'"),
    ([*MAZE_ID, "--set", "env_kwargs.size=1e400"], "size must be an int, got '1e400'"),
    (["--env", "torchrl_elm/ObjectSorting-v0", "--model", "elm", "--set", "env_kwargs.image_dir=/no/such/dir"],
     "image_dir '/no/such/dir' is not a directory"),
    (["--env", "CartPole-v9", "--model", "elm"], "Environment version `v9` for environment `CartPole` doesn't exist"),
    (["--env", "NoSuchEnv-v0", "--model", "elm"], "unknown or unusable env id 'NoSuchEnv-v0'"),
    (["--env", "", "--model", "elm"], "Malformed environment ID"),
    (["--env", "no_such_module:Foo-v0", "--model", "elm"], "No module named 'no_such_module'"),
    (["--env", "Pendulum-v1", "--model", "elm"], "has a continuous action space (BoundedContinuous); set discretize=N"),
    (["--env", "CartPole-v1", "--model", "elm", "--obs-key", "pixels"], "observation key 'pixels' does not exist"),
]


@pytest.mark.parametrize("argv, message", CASES, ids=[" ".join(c[0][1:2] + c[0][4:]) or "empty" for c in CASES])
def test_an_env_that_cannot_be_built_is_one_line(argv, message, tmp_path, capsys):
    code, _, err = run_cli(["train", *argv, "--out", str(tmp_path / "run"), *TINY], capsys)
    assert code == 2
    assert_one_line(err, message)
    assert list(tmp_path.iterdir()) == []


def _image_folder(root, kind):
    """Class folders ``a/`` and ``b/`` holding what ``kind`` says."""
    for name in ("a", "b"):
        (root / name).mkdir(parents=True)
        if kind == "corrupt":
            (root / name / "x.png").write_bytes(b"\x89PNG not really")
        elif kind == "no_images":
            (root / name / "notes.txt").write_text("no images here")
    return root


@pytest.mark.parametrize("env_id, kind, message", [
    ("torchrl_elm/ObjectSorting-v0", "corrupt", "OpenCV could not decode it"),
    ("torchrl_elm/ObjectSorting-v0", "no_images", "holds no image; expected files ending in .png"),
    ("torchrl_elm/ObjectSorting-v0", "a_file", "is not a directory"),
    ("torchrl_elm/RockPaperScissors-v0", "corrupt", "lacks the class folder(s) ['rock', 'paper', 'scissors']"),
])
def test_an_image_folder_the_env_cannot_use(env_id, kind, message, tmp_path, capsys):
    images = tmp_path / "images"
    if kind == "a_file":
        images.write_text("")
    else:
        _image_folder(images, kind)
    out = tmp_path / "run"
    code, _, err = run_cli(["train", "--env", env_id, "--model", "elm", "--set", f"env_kwargs.image_dir={images}",
                            "--out", str(out), *TINY], capsys)
    assert code == 2
    assert_one_line(err, message)
    assert not out.exists()
