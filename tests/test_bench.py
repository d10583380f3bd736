"""``torchrl-elm bench``: real tiny runs, results.json's schema, resume, the table's maths, bad input."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml

from torchrl_elm.bench.headline import END, START, headline_lines, replace_block
from torchrl_elm.bench.plan import interleave, load_recipe, parse_seeds
from torchrl_elm.bench.processes import train_command
from torchrl_elm.bench.stats import mean_ci, median_iqr
from torchrl_elm.bench.table import render_markdown, rows, speedup, table_lines
from torchrl_elm.bench.trunks import ensure_trunk
from torchrl_elm.cli import main
from torchrl_elm.recipes import RECIPES as RECIPE_FOLDER
from torchrl_elm.recipes import recipes

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
TINY = """\
frames: 400
frames_per_batch: 100
init_random_frames: 100
encoder_fit_frames: 100
eval_interval: 100
eval_episodes: 2
bellman_iterations: 2
"""
RECIPES = {
    "cartpole_elm": "env: CartPole-v1\nmodel: elm\nmodel_kwargs: {num_features: 16}\nthreshold: 20.0\n"
                    "threads: null\n",  # the bench still runs it on one thread
    "maze_elm": "env: torchrl_elm/Maze-v0\nenv_kwargs: {size: 5}\nimage_size: 16\nmodel: elm\n"
                "model_kwargs: {num_features: 32}\n",
}
RUN_KEYS = {"recipe", "task", "model", "seed", "out", "status", "exit_code", "continued", "reused", "wall_seconds",
            "peak_rss_mb", "summary", "curve", "probe"}
PROBE_KEYS = {"latency_ms_median", "latency_ms_p99", "latency_calls", "q_rmse", "optimal_action_rate",
              "oracle_states", "oracle_seed"}


@pytest.fixture(scope="module")
def configs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("configs")
    for name, text in RECIPES.items():
        (folder / f"{name}.yaml").write_text(text + TINY)
    return folder


@pytest.fixture(scope="module")
def bench(configs, tmp_path_factory):
    """One benchmark of the two tiny recipes, seed 0, both at once; its folder and printed lines."""
    out = tmp_path_factory.mktemp("bench") / "b"
    argv = ["bench", "--configs", str(configs), "--recipes", "cartpole_elm,maze_elm", "--seeds", "0", "--jobs", "2",
            "--out", str(out)]
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        assert main(argv) == 0
    return out, stdout.getvalue().splitlines()


def test_bench_writes_every_run_with_summary_probe_wall_and_rss(bench):
    out, lines = bench
    results = json.loads((out / "results.json").read_text())
    assert {"schema_version", "date", "command", "resumed", "machine", "seeds", "overrides", "recipes",
            "runs"} <= results.keys()
    assert results["command"].startswith("torchrl-elm bench --configs") and results["resumed"] == []
    assert {"cpu", "logical_cpus", "torch", "python", "jobs"} <= results["machine"].keys()
    assert [r["name"] for r in results["recipes"]] == ["cartpole_elm", "maze_elm"]
    assert [(r["task"], r["model"], r["pretrain_seconds"]) for r in results["recipes"]] == [
        ("cartpole", "elm", 0.0), ("maze", "elm", 0.0)]
    assert [(r["recipe"], r["seed"]) for r in results["runs"]] == [("cartpole_elm", 0), ("maze_elm", 0)]
    for run in results["runs"]:
        assert set(run) == RUN_KEYS
        assert run["status"] == "finished" and run["exit_code"] == 0 and not run["reused"]
        assert Path(run["out"]) == out / "runs" / run["recipe"] / "s0"
        assert run["summary"]["frames"] == 400 and run["summary"]["seed"] == 0
        assert 0 < run["summary"]["train_seconds"] < run["wall_seconds"]
        assert 50 < run["peak_rss_mb"] < 4000  # a python + torch process, in MiB
        assert yaml.safe_load((Path(run["out"]) / "config.yaml").read_text())["threads"] == 1
        curve = run["curve"]  # the periodic evaluations, every 100 of the 400 frames
        assert curve["frames"] == [100.0, 200.0, 300.0, 400.0] and len(curve["seconds"]) == 4
        assert curve["seconds"] == sorted(curve["seconds"]) and len(curve["metrics"]["return_mean"]) == 4
        probe = run["probe"]
        assert set(probe) == PROBE_KEYS and probe["latency_calls"] == 200
        assert 0 < probe["latency_ms_median"] <= probe["latency_ms_p99"]
    cartpole, maze = (r["probe"] for r in results["runs"])
    assert cartpole["q_rmse"] is None and cartpole["optimal_action_rate"] is None  # no oracle
    assert math.isfinite(maze["q_rmse"]) and maze["q_rmse"] > 0 and 0 <= maze["optimal_action_rate"] <= 1
    assert maze["oracle_states"] == 200
    progress = [line for line in lines if " seed 0: " in line]
    assert len(progress) == 2 and "[1/2 done, ETA" in progress[0] and progress[1].endswith("[2/2 done]")
    assert all("final return" in line for line in progress)
    assert lines[-2:] == [str(out / "results.md"), str(out / "curves.png")]


def test_results_md_has_a_row_per_task_and_model_and_the_png(bench):
    out, _ = bench
    text = (out / "results.md").read_text()
    assert "Command: `torchrl-elm bench" in text and "Machine: " in text and "Date: " in text
    row = {line.split("|")[1].strip(): line for line in text.splitlines() if line.startswith("| cartpole")
           or line.startswith("| maze")}
    assert set(row) == {"cartpole", "maze"}
    cells = [c.strip() for c in row["cartpole"].split("|")[1:-1]]
    assert cells[1] == "elm" and cells[7:11] == ["–", "–", "–", "–"]  # no DQN row, no oracle
    assert "*Q RMSE*" in text and "*speed-up vs DQN*" in text
    assert (out / "curves.png").read_bytes().startswith(PNG_MAGIC)


def test_render_rewrites_md_and_png_from_results_json_alone(bench, tmp_path, capsys):
    out, _ = bench
    copy = tmp_path / "copy"  # results.json without the run folders (deleted to save space)
    copy.mkdir()
    shutil.copy(out / "results.json", copy)
    before = (out / "results.md").read_text()
    assert main(["bench", "--render", str(copy)]) == 0
    assert (copy / "results.md").read_text() == before
    assert (copy / "curves.png").read_bytes().startswith(PNG_MAGIC)
    assert capsys.readouterr().out.split() == [str(copy / "results.md"), str(copy / "curves.png")]


def test_render_of_records_without_curves_reads_their_folders_or_keeps_the_figure(bench, tmp_path, capsys, caplog):
    out, _ = bench
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    results = json.loads((copy / "results.json").read_text())
    for run in results["runs"]:  # as a results.json written before the curves were kept
        del run["curve"]
        run["out"] = str(copy / Path(run["out"]).relative_to(out))
    (copy / "results.json").write_text(json.dumps(results))
    (copy / "curves.png").unlink()
    later = copy / "runs" / "cartpole_elm" / "s0" / "summary.json"  # a later run trained into this folder
    kept = later.read_text()
    later.write_text(json.dumps(json.loads(kept) | {"train_seconds": 1.0}))
    assert main(["bench", "--render", str(copy)]) == 0
    assert [r.get("curve") for r in json.loads((copy / "results.json").read_text())["runs"]][0] is None
    assert "holds another run than its record's" in caplog.text
    later.write_text(kept)
    assert main(["bench", "--render", str(copy)]) == 0
    assert (copy / "curves.png").read_bytes().startswith(PNG_MAGIC)  # read from the run folders
    recorded = json.loads((copy / "results.json").read_text())["runs"]
    assert [r["curve"] for r in recorded] == [r["curve"] for r in json.loads((out / "results.json").read_text())["runs"]]
    for run in recorded:
        del run["curve"]
    (copy / "results.json").write_text(json.dumps(results | {"runs": recorded}))
    shutil.rmtree(copy / "runs")
    drawn = (copy / "curves.png").read_bytes()
    assert main(["bench", "--render", str(copy)]) == 0
    assert (copy / "curves.png").read_bytes() == drawn  # the only figure of those runs is kept
    assert capsys.readouterr().out.split()[-1] == str(copy / "results.md")
    assert "no curve for maze_elm seed 0: its record has none" in caplog.text
    assert "curves.png left as it was" in caplog.text


def test_render_probes_the_finished_runs_a_stopped_bench_left_unprobed(bench, tmp_path, capsys):
    out, _ = bench
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    results = json.loads((copy / "results.json").read_text())
    probed = {r["recipe"]: r["probe"] for r in results["runs"]}
    results["runs"][1]["probe"] = None  # maze_elm: as if the bench had been stopped before its probes
    (copy / "results.json").write_text(json.dumps(results))
    assert main(["bench", "--render", str(copy)]) == 0
    after = {r["recipe"]: r["probe"] for r in json.loads((copy / "results.json").read_text())["runs"]}
    assert after["cartpole_elm"] == probed["cartpole_elm"]  # a run with its probe is not probed again
    assert set(after["maze_elm"]) == PROBE_KEYS and after["maze_elm"]["q_rmse"] == probed["maze_elm"]["q_rmse"]
    captured = capsys.readouterr()
    assert captured.err.strip().splitlines()[-1] == f"probed {results['runs'][1]['out']}"
    assert captured.out.split() == [str(copy / "results.md"), str(copy / "curves.png")]


def test_a_stopped_render_keeps_the_probes_it_had_made(bench, tmp_path, monkeypatch):
    from torchrl_elm.bench import runner

    out, _ = bench
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    results = json.loads((copy / "results.json").read_text())
    for run in results["runs"][:2]:
        run["probe"] = None
    (copy / "results.json").write_text(json.dumps(results))
    made = []

    def probe_then_stop(folder):
        if made:
            raise KeyboardInterrupt  # Ctrl-C during the second probe
        made.append(folder)
        return {"q_rmse": 0.5}

    monkeypatch.setattr(runner, "probe_checkpoint", probe_then_stop)
    with pytest.raises(KeyboardInterrupt):
        runner.probe_missing(copy)
    after = json.loads((copy / "results.json").read_text())["runs"]
    assert made == [results["runs"][0]["out"]]
    assert after[0]["probe"] == {"q_rmse": 0.5} and after[1]["probe"] is None


def test_resume_reruns_only_the_run_that_is_missing(bench, configs, tmp_path, capsys):
    out, _ = bench
    copy = tmp_path / "b"
    shutil.copytree(out, copy)
    kept = copy / "runs" / "cartpole_elm" / "s0" / "summary.json"
    kept_mtime = kept.stat().st_mtime_ns
    old = json.loads((copy / "results.json").read_text())
    shutil.rmtree(copy / "runs" / "maze_elm" / "s0")  # as if the benchmark died before this run
    argv = ["bench", "--configs", str(configs), "--recipes", "cartpole_elm,maze_elm", "--seeds", "0", "--out",
            str(copy), "--jobs", "1"]
    assert main(argv) == 2  # results.json there: not without --resume
    assert "pass --resume" in capsys.readouterr().err
    assert main([*argv, "--resume"]) == 0
    progress = [line for line in capsys.readouterr().out.splitlines() if " seed 0: " in line]
    assert len(progress) == 1 and progress[0].startswith("maze_elm seed 0: ")
    assert kept.stat().st_mtime_ns == kept_mtime
    assert (copy / "runs" / "maze_elm" / "s0" / "summary.json").is_file()
    results = json.loads((copy / "results.json").read_text())
    cartpole, maze = results["runs"]
    assert cartpole["reused"] and cartpole["wall_seconds"] == old["runs"][0]["wall_seconds"]
    assert cartpole["probe"] == old["runs"][0]["probe"] and cartpole["curve"] == old["runs"][0]["curve"]
    assert not maze["reused"] and maze["status"] == "finished" and maze["probe"]["q_rmse"] is not None
    assert results["date"] == old["date"] and len(results["resumed"]) == 1


def test_resume_continues_a_killed_run(configs, tmp_path, capsys):
    out = tmp_path / "b"
    recipe = load_recipe("maze_elm", configs)
    overrides = ["frames=1000", "eval_interval=1000", "checkpoint_every=1"]
    folder = out / "runs" / "maze_elm" / "s0"
    partial = folder.parent / ".s0.partial"
    folder.parent.mkdir(parents=True)
    proc = subprocess.Popen(train_command(recipe.config, 0, folder, overrides), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env={**os.environ, "OMP_NUM_THREADS": "1"})
    deadline = time.monotonic() + 120
    while not (partial / "checkpoint.pt").is_file() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert (partial / "checkpoint.pt").is_file() and not (folder / "summary.json").exists()
    argv = ["bench", "--configs", str(configs), "--recipes", "maze_elm", "--seeds", "0", "--out", str(out),
            "--resume", *[f"--set={o}" for o in overrides]]
    assert main(argv) == 0
    (run,) = json.loads((out / "results.json").read_text())["runs"]
    assert run["continued"] and run["status"] == "finished" and run["summary"]["frames"] == 1000
    assert (folder / "summary.json").is_file() and not partial.exists()


def test_a_failed_run_is_recorded_and_counted(tmp_path, capsys):
    configs = tmp_path / "configs"
    configs.mkdir()
    (configs / "maze_elm.yaml").write_text(RECIPES["maze_elm"].replace("size: 5", "size: 1") + TINY)
    out = tmp_path / "b"
    assert main(["bench", "--configs", str(configs), "--task", "maze", "--models", "elm", "--seeds", "0",
                 "--out", str(out)]) == 1
    assert "maze_elm seed 0: FAILED (exit code 2" in capsys.readouterr().out
    (run,) = json.loads((out / "results.json").read_text())["runs"]
    assert run["status"] == "failed" and run["summary"] is None and run["probe"] is None
    assert "| maze | elm | 0/1 (1 failed) | – |" in (out / "results.md").read_text()


@pytest.mark.parametrize("args,message", [
    (["--recipes", "maze_elmo"], "unknown recipe 'maze_elmo'"),
    (["--task", "maze", "--models", "elm,foo"], "unknown model 'foo'"),
    (["--configs", str(RECIPE_FOLDER), "--task", "cartpole", "--models", "elm,helm"],
     f"no recipe cartpole_helm.yaml in {RECIPE_FOLDER}; recipes of cartpole: cartpole_dqn, cartpole_elm"),
    (["--task", "mars", "--models", "elm"], "unknown task 'mars'"),
    (["--recipes", "maze_elm", "--seeds", "0-x"], "--seeds must be like 0-4 or 0,2,5 (non-negative integers), got '0-x'"),
    (["--recipes", "maze_elm", "--seeds", "3-1"], "'3-1' runs backwards"),
    (["--recipes", "maze_elm", "--seeds", "0,0"], "repeats seed(s) [0]"),
    (["--recipes", "maze_elm", "--jobs", "0"], "--jobs must be >= 1, got 0"),
    (["--recipes", "maze_elm", "--set", "framez=3"], "unknown config key 'framez'"),
    (["--recipes", "maze_elm", "--set", "frames=-3"], "frames must be >= 1, got -3"),
    (["--task", "maze"], "--task maze needs --models"),
    ([], "one of --recipes NAME,..., --task TASK --models MODEL,... or --tier TIER"),
    (["--tier", "hard", "--task", "maze", "--models", "elm"], "got --task and --tier"),
    (["--tier", "hard", "--models", "elm"], "--tier runs every recipe of the tier"),
])
def test_bad_input_exits_2_with_one_line_naming_the_value(configs, tmp_path, capsys, args, message):
    out = tmp_path / "b"
    assert main(["bench", "--configs", str(configs), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_a_tier_benches_every_shipped_recipe_of_it(tmp_path, monkeypatch, capsys):
    import torchrl_elm.bench.report as report
    import torchrl_elm.bench.runner as runner

    planned = []
    monkeypatch.setattr(runner, "run_bench", lambda spec, on_run: planned.append(spec) or {"runs": []})
    monkeypatch.setattr(report, "render", lambda out: [])
    assert main(["bench", "--tier", "hard", "--seeds", "0", "--out", str(tmp_path / "b")]) == 0
    names = {r.name for r in planned[0].recipes}
    assert names == {r.name for r in recipes() if "hard" in r.tags}
    assert {"maze_unseen7_helm", "maze_unseen7_dqn", "rock_paper_scissors_patterned_lrf"} <= names


def test_render_of_a_folder_without_results(tmp_path, capsys):
    assert main(["bench", "--render", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "no results.json in" in err and len(err.splitlines()) == 1


# ------------------------------------------------------------------ pure: plan, stats, table
def test_seeds_and_interleaved_order():
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("2, 0-1,9") == [2, 0, 1, 9]
    a, b = (load_recipe(n) for n in ("maze_elm", "maze_helm"))
    assert [(r.name, s) for r, s in interleave([a, b], [3, 4])] == [
        ("maze_elm", 3), ("maze_helm", 3), ("maze_elm", 4), ("maze_helm", 4)]
    assert (a.task, a.model) == ("maze", "elm")
    chelm = load_recipe("object_sorting_chelm")
    assert chelm.task == "object_sorting" and chelm.trunk == str(RECIPE_FOLDER / "trunks" / "digits_c16-32_32px.pt")


def test_trunk_seconds_are_read_and_a_missing_builder_is_named(tmp_path):
    assert ensure_trunk(None, root=tmp_path) == 0.0
    (tmp_path / "t.pt").write_bytes(b"weights")
    (tmp_path / "t.pt.json").write_text('{"seconds": 6.5}')  # what recipes/pretrain_trunk.py writes
    assert ensure_trunk("t.pt", root=tmp_path) == 6.5
    with pytest.raises(FileNotFoundError, match=r"trunk 'missing.pt' is missing and so is .*pretrain_trunk.py"):
        ensure_trunk("missing.pt", root=tmp_path)


def test_a_dqn_run_as_trunk_counts_its_training_seconds(tmp_path):
    (tmp_path / "dqn").mkdir()
    with pytest.raises(FileNotFoundError, match="no summary.json"):
        ensure_trunk("dqn", root=tmp_path)
    (tmp_path / "dqn" / "summary.json").write_text('{"train_seconds": 41.5, "model": "dqn"}')
    assert ensure_trunk("dqn", root=tmp_path) == 41.5


def test_stats():
    assert median_iqr([4.0, 1.0, 3.0, 2.0]) == (2.5, 1.75, 3.25)
    m, h = mean_ci([1.0, 2.0, 3.0])
    assert m == 2.0 and h == pytest.approx(4.303 * 1.0 / math.sqrt(3))


def _run(recipe, seed, *, solve_s=None, solve_f=None, train_s=100.0, frames=10000, ret=1.0, success=1.0,
         probe=None):
    task, model = recipe.rsplit("_", 1)
    summary = {"seed": seed, "frames": frames, "train_seconds": train_s, "eval_return_mean": ret,
               "eval_success_rate": success, "solve_seconds": solve_s, "solve_frames": solve_f}
    return {"recipe": recipe, "task": task, "model": model, "seed": seed, "status": "finished",
            "summary": summary, "wall_seconds": train_s + 5, "peak_rss_mb": 300.0 + seed,
            "probe": probe or {"latency_ms_median": 0.2, "latency_ms_p99": 0.5, "q_rmse": None,
                               "optimal_action_rate": None}}


def _results(runs, pretrain=None):
    names = list(dict.fromkeys(r["recipe"] for r in runs))
    recipes = [{"name": n, "task": n.rsplit("_", 1)[0], "model": n.rsplit("_", 1)[1],
                "pretrain_seconds": (pretrain or {}).get(n, 0.0)} for n in names]
    return {"date": "2026-12-13T12:00:00+00:00", "command": "torchrl-elm bench --task maze", "resumed": [],
            "machine": {"cpu": "EPYC", "logical_cpus": 2, "torch": "2.13", "python": "3.11", "jobs": 2},
            "recipes": recipes, "runs": runs}


def _cells(results, task, model):
    for line in table_lines(results)[2:]:
        cells = [c.strip() for c in line.split("|")[1:-1]]
        if cells[:2] == [task, model]:
            return cells
    raise AssertionError(f"no row {task} {model}")


def test_speedup_is_dqn_median_over_this_median_with_pretraining_counted():
    oracle = {"latency_ms_median": 0.1, "latency_ms_p99": 0.4, "q_rmse": 0.2, "optimal_action_rate": 0.9}
    runs = [
        _run("maze_chelm", 0, solve_s=4.0, solve_f=2000, probe=oracle),
        _run("maze_chelm", 1, solve_s=6.0, solve_f=4000, probe=oracle | {"q_rmse": 0.4, "optimal_action_rate": 0.7}),
        _run("maze_chelm", 2, solve_s=None, solve_f=None, ret=0.5, success=0.5, probe=oracle),
        _run("maze_dqn", 0, solve_s=100.0, solve_f=30000),
        _run("maze_dqn", 1, solve_s=140.0, solve_f=50000),
    ]
    results = _results(runs, pretrain={"maze_chelm": 5.0})
    chelm, dqn = rows(results)
    assert chelm["solved"] == 2 and chelm["solve_seconds"] == (10.0, 9.5, 10.5)  # 4 + 5 and 6 + 5 s
    assert chelm["solve_frames"] == (3000.0, 2500.0, 3500.0)
    assert speedup(chelm, dqn, "seconds") == {"ratio": 12.0, "lower_bound": False}  # 120 / 10
    assert speedup(chelm, dqn, "frames") == {"ratio": 40000 / 3000, "lower_bound": False}
    assert speedup(dqn, dqn, "seconds") == {"ratio": 1.0, "lower_bound": False}
    cells = _cells(results, "maze", "chelm")
    assert cells[2:5] == ["2/3", "10.0 (9.5–10.5) [incl. 5.0 s pre-training]", "3000 (2500–3500)"]
    assert cells[5] == f"0.83 ± {4.303 * 0.2886751 / math.sqrt(3):.2f}"  # mean of 1, 1, 0.5 and its t CI
    assert cells[7:13] == ["12×", "13×", "0.267", "0.83", "0.100 / 0.400", "302"]  # Q means over 3 seeds
    assert _cells(results, "maze", "dqn")[7:9] == ["1×", "1×"]


def test_speedup_is_a_lower_bound_when_dqn_solved_nothing():
    runs = [_run("slide_elm", 0, solve_s=2.0, solve_f=1000),
            _run("slide_dqn", 0, train_s=50.0, frames=20000, ret=0.1),
            _run("slide_dqn", 1, train_s=70.0, frames=20000, ret=0.2)]
    results = _results(runs)
    elm, dqn = rows(results)
    assert speedup(elm, dqn, "seconds") == {"ratio": 30.0, "lower_bound": True}  # median(50, 70) / 2
    assert _cells(results, "slide", "elm")[7:9] == ["> 30×", "> 20×"]
    assert _cells(results, "slide", "dqn")[2:5] == ["0/2", "–", "–"]
    assert _cells(results, "slide", "dqn")[7:9] == ["–", "–"]  # it solved nothing itself


def test_no_speedup_without_a_dqn_row_or_a_solved_seed():
    runs = [_run("cartpole_elm", 0, solve_s=3.0, solve_f=2000, success=None),
            _run("maze_elm", 0), _run("maze_dqn", 0, solve_s=10.0, solve_f=5000)]
    results = _results(runs)
    cartpole, maze, _ = rows(results)
    assert speedup(cartpole, None, "seconds") is None
    assert speedup(maze, rows(results)[2], "frames") is None  # maze_elm solved no seed
    assert _cells(results, "cartpole", "elm")[6:9] == ["–", "–", "–"]  # no success reported, no DQN row
    assert _cells(results, "maze", "elm")[7:9] == ["–", "–"]
    text = render_markdown(results)
    assert text.startswith("# torchrl-elm bench\n") and "Command: `torchrl-elm bench --task maze`" in text
    assert "Machine: EPYC (2 logical CPUs), torch 2.13" in text and "lower bound" in text
    assert "Note:" not in text
    noted = render_markdown(results | {"note": "maze_dqn rows removed: its recipe changed"})
    assert "\nNote: maze_dqn rows removed: its recipe changed\n" in noted  # why rows of the command are missing


def test_the_headline_picks_the_fastest_elm_and_judges_the_claim():
    runs = [_run("maze_helm", s, solve_s=10.0 + s, solve_f=5000) for s in range(3)]
    runs += [_run("maze_lrf", s, solve_s=5.0, solve_f=4000) if s else _run("maze_lrf", s) for s in range(3)]
    runs += [_run("maze_elm", 0, solve_s=1.0, solve_f=1000), _run("maze_elm", 1), _run("maze_elm", 2)]  # 1/3
    runs += [_run("maze_dqn", s, solve_s=200.0, solve_f=40000) for s in range(3)]
    runs += [_run("sorting_lrf", 0, solve_s=2.0, solve_f=500), _run("sorting_dqn", 0, solve_s=3.0, solve_f=2000)]
    lines = headline_lines([_results(runs)])
    maze = [c.strip() for c in lines[2].split("|")[1:-1]]
    assert maze[:3] == ["maze", "lrf", "2/3"]  # elm is faster but solved 1 of 3 seeds: not counted
    assert maze[8] == "40× / 10×" and maze[10] == "yes (40×)"
    sorting = [c.strip() for c in lines[3].split("|")[1:-1]]
    assert sorting[10] == "no: 1.5×"
    worse = [_run("maze_lrf", 0, solve_s=1.0, solve_f=500, ret=0.5, success=0.5),
             _run("maze_dqn", 0, solve_s=90.0, solve_f=9000)]
    assert headline_lines([_results(worse)])[2].endswith("| no: final return 0.50 vs DQN's 1.00 |")
    slower_but_as_good = [*worse, _run("maze_helm", 0, solve_s=3.0, solve_f=900)]
    line = [c.strip() for c in headline_lines([_results(slower_but_as_good)])[2].split("|")[1:-1]]
    assert line[1] == "helm" and line[10] == "yes (30×)"  # the fastest ELM at DQN's quality


def test_the_headline_judges_quality_on_the_return_the_threshold_is_on():
    def sorting(recipe, ret, success, solve_s):
        run = _run(recipe, 0, solve_s=solve_s, solve_f=500, ret=ret, success=success)
        run["summary"]["threshold"] = 8.0
        return run

    # every object sorted in 60% of the episodes against 100%, a return 0.1 below: within 2% of 8
    close = [sorting("sorting_lrf", 9.9, 0.6, 1.0), sorting("sorting_dqn", 10.0, 1.0, 20.0)]
    line = [c.strip() for c in headline_lines([_results(close)])[2].split("|")[1:-1]]
    assert line[9] == "9.90 / 10.00" and line[10] == "yes (20×)"
    far = [sorting("sorting_lrf", 9.0, 0.6, 1.0), sorting("sorting_dqn", 10.0, 1.0, 20.0)]
    assert headline_lines([_results(far)])[2].endswith("| no: final return 9.00 vs DQN's 10.00 |")


def test_the_headline_block_replaces_only_its_markers():
    text = f"intro\n{START}\nold table\n{END}\nrest\n"
    assert replace_block(text, "new\n") == f"intro\n{START}\nnew\n{END}\nrest\n"
    with pytest.raises(ValueError, match="has no"):
        replace_block("no markers", "new")


def test_the_headline_script_rewrites_the_readme_block(tmp_path):
    from tests.scripts import load_recipe_script
    from torchrl_elm.bench.runner import SCHEMA_VERSION

    bench = tmp_path / "bench"
    bench.mkdir()
    runs = [_run("maze_helm", 0, solve_s=2.0, solve_f=5000), _run("maze_dqn", 0, solve_s=300.0, solve_f=40000)]
    (bench / "results.json").write_text(json.dumps(_results(runs) | {"schema_version": SCHEMA_VERSION}))
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n{START}\nstale\n{END}\nafter\n")
    assert load_recipe_script("headline").main([str(bench), "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert "stale" not in text and text.endswith(f"{END}\nafter\n")
    assert "| maze | helm | 1/1 | 2.0 | 5000 | 1/1 | 300.0 | 40000 | 150× / 8× | 1.00 / 1.00 | yes (150×) |" in text
    assert "torchrl-elm bench --task maze" in text  # where the figures come from
