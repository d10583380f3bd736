"""recipes/check_defaults.py: a pair's runs scored against the env's threshold, tabled and saved."""

from __future__ import annotations

import json
import subprocess

import pytest

from tests.scripts import load_recipe_script

script = load_recipe_script("check_defaults")


def summary(eval_return: float, solve_frames: int | None, threshold: float = 0.9) -> dict:
    return {"eval_return_mean": eval_return, "eval_success_rate": eval_return, "threshold": threshold,
            "solve_frames": solve_frames, "solve_seconds": None if solve_frames is None else solve_frames / 100,
            "frames": 20000, "train_seconds": 200.0}


def test_a_finished_run_is_read_back_on_resume_and_passes_only_at_the_threshold(tmp_path):
    for seed, (ret, frames) in enumerate([(1.0, 14000), (0.85, None)]):
        run_dir = tmp_path / "torchrl_elm_Maze-v0_chelm" / f"s{seed}"
        run_dir.mkdir(parents=True)
        (run_dir / "summary.json").write_text(json.dumps(summary(ret, frames)))
    runs = [script.run_pair("torchrl_elm/Maze-v0", "chelm", seed, tmp_path, resume=True) for seed in (0, 1)]
    assert [r["passed"] for r in runs] == [True, False]
    assert runs[0]["recipe"] is None and runs[0]["solve_frames"] == 14000
    assert runs[0]["curve"] is None  # a folder without evaluation logs


def test_a_runs_periodic_evaluations_are_kept_in_its_row(tmp_path):
    run_dir = tmp_path / "torchrl_elm_Maze-v0_helm" / "s0"
    scalars = run_dir / "logs" / "s0" / "scalars"
    for name, rows in {"eval/return_mean": "2000,0.25\n4000,1.0\n", "eval/success_rate": "2000,0.25\n4000,1.0\n",
                       "time/train_seconds": "2000,3.0\n4000,7.0\n"}.items():
        csv = scalars / f"{name}.csv"
        csv.parent.mkdir(parents=True, exist_ok=True)
        csv.write_text(rows)
    (run_dir / "config.yaml").write_text("env: torchrl_elm/Maze-v0\nmodel: helm\n")
    (run_dir / "summary.json").write_text(json.dumps(summary(1.0, 4000)))
    row = script.run_pair("torchrl_elm/Maze-v0", "helm", 0, tmp_path, resume=True)
    assert row["curve"] == {"frames": [2000.0, 4000.0], "seconds": [3.0, 7.0],
                            "metrics": {"return_mean": [0.25, 1.0], "success_rate": [0.25, 1.0]}}


def test_the_table_counts_passes_errors_and_the_recipe_and_both_files_are_written(tmp_path):
    def run(seed, ret, frames, recipe="maze_helm"):
        return {"env": "torchrl_elm/Maze-v0", "model": "helm", "seed": seed, "recipe": recipe,
                "passed": ret >= 0.9, **summary(ret, frames)}

    runs = [run(0, 1.0, 6000), run(1, 0.8, None), run(2, 1.0, 8000),
            {"env": "torchrl_elm/Maze-v0", "model": "helm", "seed": 3, "error": "exit code 1"}]
    bare = [{**run(0, 0.1, None), "model": "kpelm", "recipe": None}]
    rows = script.table(runs + bare).splitlines()[2:]
    assert rows == ["| torchrl_elm/Maze-v0 | helm | recipe `maze_helm` | 2/4 (1 failed) | 0.93 | 7,000 / 70.0 |",
                    "| torchrl_elm/Maze-v0 | kpelm | bare defaults | 0/1 | 0.10 | – |"]
    script.write_results(tmp_path / "out", runs, command=["check_defaults.py"])
    saved = json.loads((tmp_path / "out" / "results.json").read_text())
    assert saved["runs"] == runs and saved["command"] == ["check_defaults.py"] and "cpu" in saved["machine"]
    assert (tmp_path / "out" / "results.md").read_text() == script.table(runs) + "\n"


def test_rescore_evaluates_a_run_on_more_episodes_once_and_the_table_shows_their_mean(tmp_path, monkeypatch):
    run_dir = tmp_path / "torchrl_elm_SlidePuzzle-v0_helm" / "s0"
    run_dir.mkdir(parents=True)
    (run_dir / "summary.json").write_text(json.dumps(summary(0.95, 16000)))
    calls = []

    def fake_eval(cmd, **kwargs):
        calls.append(cmd)
        return subprocess.CompletedProcess(cmd, 0, stdout=json.dumps({"return_mean": 0.87, "success_rate": 0.87}))

    monkeypatch.setattr(script.subprocess, "run", fake_eval)
    row = script.run_pair("torchrl_elm/SlidePuzzle-v0", "helm", 0, tmp_path, resume=True, rescore_episodes=100)
    assert calls[0][-4:] == ["--checkpoint", str(run_dir), "--episodes", "100"]
    assert row["passed"] and row["rescore_return_mean"] == 0.87 and row["rescore_episodes"] == 100
    assert json.loads((run_dir.parent / "held_out_100" / "s0.json").read_text())["return_mean"] == 0.87
    script.run_pair("torchrl_elm/SlidePuzzle-v0", "helm", 0, tmp_path, resume=True, rescore_episodes=100)
    assert len(calls) == 1  # a resumed run keeps its re-score
    header, _, line = script.table([row]).splitlines()
    assert header.endswith("| on 100 episodes (mean) |") and line.endswith("| 0.95 | 16,000 / 160.0 | 0.87 |")


def test_a_rescore_of_fewer_than_one_episode_is_refused_naming_the_value(capsys):
    with pytest.raises(SystemExit):
        script.main(["--pairs", "torchrl_elm/Maze-v0:helm", "--rescore-episodes", "0"])
    assert "--rescore-episodes must be >= 1, got 0" in capsys.readouterr().err
