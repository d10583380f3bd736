"""Output paths, permissions and reruns: a finished run is never touched by a run that cannot start."""

from __future__ import annotations

import json
import shutil

import pytest

from tests.hostile.helpers import (
    CARTPOLE,
    MAZE,
    TINY,
    assert_one_line,
    figures,
    run_cli,
    run_cli_unprivileged,
    shared_tmp,
    siblings,
    snapshot,
)
from torchrl_elm.cli import main


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """A finished CartPole run (seed 1) with a user's file and an old W&B run in its folder."""
    out = tmp_path_factory.mktemp("finished") / "run"
    assert main(["train", *CARTPOLE, "--seed", "1", "--out", str(out), *TINY]) == 0
    (out / "greedy.gif").write_bytes(b"GIF89a a user's video")
    (out / "wandb" / "offline-run-old").mkdir(parents=True)
    (out / "wandb" / "offline-run-old" / "run-old.wandb").write_bytes(b":W&B")
    return out


@pytest.fixture
def run_dir(finished_run, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(finished_run, out)
    return out


def test_out_is_a_file(tmp_path, capsys):
    out = tmp_path / "notes.txt"
    out.write_text("mine")
    code, _, err = run_cli(["train", *CARTPOLE, "--out", str(out), *TINY], capsys)
    assert code == 2
    assert_one_line(err, f"--out '{out}' is a file, not a folder")
    assert out.read_text() == "mine" and siblings(out) == []


def test_out_under_a_file(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    code, _, err = run_cli(["train", *CARTPOLE, "--out", str(tmp_path / "file" / "run"), *TINY], capsys)
    assert code == 2
    assert_one_line(err, "cannot be created", "is a file")


def test_out_in_a_folder_without_write_permission(finished_run):  # the fixture imports what training needs
    with shared_tmp() as tmp:
        locked = tmp / "locked"
        locked.mkdir(mode=0o555)
        code, err = run_cli_unprivileged(["train", *CARTPOLE, "--out", str(locked / "run"), *TINY])
        assert list(locked.iterdir()) == []
    assert code == 2
    assert_one_line(err, "is not writable: no write permission on")


def test_a_read_only_finished_run_is_refused_before_training(finished_run):
    with shared_tmp() as tmp:
        out = tmp / "run"
        shutil.copytree(finished_run, out)
        before = snapshot(out)
        out.chmod(0o555)
        code, err = run_cli_unprivileged(["train", *CARTPOLE, "--out", str(out), *TINY])
        assert snapshot(out) == before
    assert code == 2
    assert_one_line(err, "is not writable")


def test_a_folder_of_other_folders_is_not_replaced(tmp_path, capsys):
    out = tmp_path / "home"
    (out / "papers").mkdir(parents=True)
    (out / "papers" / "thesis.tex").write_text("years of work")
    code, _, err = run_cli(["train", *CARTPOLE, "--out", str(out), *TINY], capsys)
    assert code == 2
    assert_one_line(err, "holds folders but no run (papers)", "choose a new one, or an empty one")
    assert (out / "papers" / "thesis.tex").read_text() == "years of work" and siblings(out) == []


def test_a_log_file_the_caller_keeps_writing_lands_in_the_new_run(tmp_path, capsys):
    out = tmp_path / "run"  # what recipes/run_recipes.py does: stdout.log first, then the run
    out.mkdir()
    with open(out / "stdout.log", "w") as log:
        log.write("before\n")
        log.flush()
        code, _, _ = run_cli(["train", *CARTPOLE, "--out", str(out), *TINY], capsys)
        log.write("after\n")
    assert code == 0 and figures(out)["frames"] == 120
    assert (out / "stdout.log").read_text() == "before\nafter\n"


@pytest.mark.parametrize("extra, message", [
    (["--set", "init_random_frames=5000"], "leaves no frames after the 5000 warm-up frames"),
    (["--env", "CartPol-v1"], "unknown or unusable env id 'CartPol-v1'"),
    (["--set", "env_kwargs.bogus=1"], "bad env_kwargs"),
    (["--set", "model_kwargs.num_features=-1"], "num_features must be a positive int"),
])
def test_a_rerun_that_cannot_start_leaves_the_finished_run_alone(run_dir, extra, message, capsys):
    before = snapshot(run_dir)
    code, _, err = run_cli(["train", *CARTPOLE, "--out", str(run_dir), *TINY, *extra], capsys)
    assert code == 2
    assert_one_line(err, message)
    assert snapshot(run_dir) == before and siblings(run_dir) == []


def test_a_rerun_replaces_the_run_whole_and_keeps_the_users_files(run_dir, capsys):
    old_summary = json.loads((run_dir / "summary.json").read_text())
    code, out, _ = run_cli(["train", *CARTPOLE, "--seed", "2", "--out", str(run_dir), *TINY], capsys)
    assert code == 0
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["seed"] == 2 and old_summary["seed"] == 1
    assert json.loads(out.split("\nresults:")[0]) == summary
    assert (run_dir / "greedy.gif").read_bytes() == b"GIF89a a user's video"
    assert (run_dir / "wandb" / "offline-run-old" / "run-old.wandb").read_bytes() == b":W&B"
    steps = (run_dir / "logs" / "run" / "scalars" / "eval" / "return_mean.csv").read_text().split()
    assert [row.split(",")[0] for row in steps] == ["80", "120"]  # one run's evaluations, not two
    assert siblings(run_dir) == []


def test_stale_leftovers_of_crashed_runs_are_removed(run_dir, capsys):
    (run_dir.parent / ".run.partial-abc123.tmp").mkdir()
    (run_dir.parent / "..run.commit.xyz.tmp").write_text("{")
    (run_dir / ".checkpoint.pt.q1w2e3.tmp").write_bytes(b"\0" * 1000)  # an older version's half-written checkpoint
    code, _, _ = run_cli(["train", *CARTPOLE, "--out", str(run_dir), *TINY], capsys)
    assert code == 0
    assert siblings(run_dir) == [] and not list(run_dir.glob(".*.tmp"))


def test_a_new_run_discards_an_unfinished_one(tmp_path, capsys):
    out = tmp_path / "run"
    partial = tmp_path / ".run.partial"
    partial.mkdir()
    (partial / "config.yaml").write_text("frames: 5\n")
    code, _, _ = run_cli(["train", *CARTPOLE, "--out", str(out), *TINY], capsys)
    assert code == 0
    assert figures(out)["frames"] == 120 and siblings(out) == []


@pytest.mark.parametrize("argv, message", [
    (["train", "--resume", "{tmp}/never"], "nothing to resume in '{tmp}/never': no unfinished run (.never.partial is absent)"),
    (["train", "--resume", "{run}"], "nothing to resume in '{run}': its run is finished"),
    (["train", "--resume", "{run}", "--env", "CartPole-v1", "--set", "frames=5"], "drop --env, --set"),
])
def test_resume_without_an_unfinished_run(run_dir, argv, message, capsys):
    fill = {"tmp": run_dir.parent, "run": run_dir}
    before = snapshot(run_dir)
    code, _, err = run_cli([a.format(**fill) for a in argv], capsys)
    assert code == 2
    assert_one_line(err, message.format(**fill))
    assert snapshot(run_dir) == before


def test_eval_rejects_a_video_name_before_evaluating(run_dir, capsys):
    code, out, err = run_cli(["eval", "--checkpoint", str(run_dir), "--video", str(run_dir / "v.avi")], capsys)
    assert code == 2 and out == ""
    assert_one_line(err, "video file must end in .gif or .mp4")


def test_eval_video_into_an_unwritable_folder(tmp_path, capsys):
    maze = tmp_path / "maze"
    assert main(["train", *MAZE, "--out", str(maze), *TINY]) == 0
    assert run_cli(["eval", "--checkpoint", str(maze), "--video", str(tmp_path / "v.gif")], capsys)[0] == 0
    with shared_tmp() as tmp:
        out = tmp / "maze"
        shutil.copytree(maze, out)
        for path in [out, *out.rglob("*")]:
            path.chmod(0o777 if path.is_dir() else 0o666)
        locked = tmp / "locked"
        locked.mkdir(mode=0o555)
        code, err = run_cli_unprivileged(["eval", "--checkpoint", str(out), "--video", str(locked / "v.gif")])
    assert code == 2
    assert_one_line(err, "Permission denied")


def test_a_symlinked_out_replaces_the_folder_it_points_to(run_dir, capsys):
    link = run_dir.parent / "latest"
    link.symlink_to(run_dir.name)
    code, _, _ = run_cli(["train", *CARTPOLE, "--seed", "3", "--out", str(link), *TINY], capsys)
    assert code == 0
    assert link.is_symlink() and figures(link)["seed"] == 3 and figures(run_dir)["seed"] == 3
    assert sorted(p.name for p in run_dir.parent.iterdir()) == ["latest", "run"]


def test_the_root_folder_is_not_a_run_folder(capsys):
    code, _, err = run_cli(["train", *CARTPOLE, "--out", "/", *TINY], capsys)
    assert code == 2
    assert_one_line(err, "--out '/' is not a folder name")
