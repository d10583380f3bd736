"""Learning curves from real tiny runs: parsed lengths, the mean/min–max band, the PNG, the CLI."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from torchrl_elm.cli import main
from torchrl_elm.plots import Curve, mean_band, plot_curves, plot_runs, read_run

# 40 warm-up frames, then batches of 40 up to 160, an evaluation every 40: at 40 (right after the
# warm-up's solve), 80, 120 and 160.
TINY = ["--set", "frames=160", "--set", "frames_per_batch=40", "--set", "init_random_frames=40",
        "--set", "encoder_fit_frames=40", "--set", "eval_interval=40", "--set", "eval_episodes=2",
        "--set", "bellman_iterations=2", "--set", "progress=false", "--model", "elm",
        "--set", "model_kwargs.num_features=16"]
EVAL_FRAMES = [40, 80, 120, 160]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two CartPole seeds and one pixel maze (which logs a success rate)."""
    root = tmp_path_factory.mktemp("runs")
    for seed in (0, 1):
        assert main(["train", "--no-recipe", "--env", "CartPole-v1", "--seed", str(seed), "--out", str(root / f"cartpole{seed}"),
                     *TINY]) == 0
    assert main(["train", "--no-recipe", "--env", "torchrl_elm/Maze-v0", "--out", str(root / "maze"), "--set", "env_kwargs.size=5",
                 "--set", "image_size=16", *TINY]) == 0
    return root


def test_read_run_gives_one_point_per_periodic_evaluation(runs):
    curve = read_run(runs / "cartpole0")
    assert curve.label == "CartPole-v1 / elm" and curve.run == runs / "cartpole0"
    assert curve.frames.tolist() == EVAL_FRAMES
    assert len(curve.seconds) == len(EVAL_FRAMES) and (np.diff(curve.seconds) > 0).all() and curve.seconds[0] > 0
    assert set(curve.metrics) == {"return_mean"} and len(curve.metrics["return_mean"]) == len(EVAL_FRAMES)
    assert (curve.metrics["return_mean"] >= 1).all()  # CartPole pays 1 per step
    maze = read_run(runs / "maze")
    assert maze.label == "torchrl_elm/Maze-v0 / elm"
    assert set(maze.metrics) == {"return_mean", "success_rate"}
    assert len(maze.metrics["success_rate"]) == len(EVAL_FRAMES)
    assert ((maze.metrics["success_rate"] >= 0) & (maze.metrics["success_rate"] <= 1)).all()


@pytest.mark.parametrize("x", ["frames", "seconds", "both"])
def test_plot_runs_writes_a_png(runs, tmp_path, x):
    dirs = [runs / "cartpole0", runs / "cartpole1", runs / "maze"]
    path = plot_runs(dirs, tmp_path / "sub" / f"{x}.png", x=x)
    data = path.read_bytes()
    assert data.startswith(PNG_MAGIC) and len(data) > 10_000


def test_mean_band_holds_each_runs_latest_evaluation():
    early = Curve("a", frames=np.array([10, 20]), seconds=np.array([1.0, 2.0]),
                  metrics={"return_mean": np.array([0.0, 4.0])})
    late = Curve("a", frames=np.array([15, 30]), seconds=np.array([1.5, 4.0]),
                 metrics={"return_mean": np.array([2.0, 8.0])})
    grid, mean, low, high = mean_band([early, late], "frames", "return_mean")
    assert grid.tolist() == [10, 15, 20, 30]
    assert mean.tolist() == [0.0, 1.0, 3.0, 6.0]  # at 10 only `early` counts; at 30 it holds 4
    assert low.tolist() == [0.0, 0.0, 2.0, 4.0] and high.tolist() == [0.0, 2.0, 4.0, 8.0]
    assert mean_band([early, late], "seconds", "return_mean")[0].tolist() == [1.0, 1.5, 2.0, 4.0]


def test_plot_curves_takes_curves_built_by_hand(tmp_path):
    baseline = Curve("DQN baseline", frames=np.array([1000, 2000, 3000]), seconds=np.array([5.0, 11.0, 18.0]),
                     metrics={"return_mean": np.array([20.0, 80.0, 200.0])})
    path = plot_curves([baseline], tmp_path / "baseline.png", x="seconds")
    assert path.read_bytes().startswith(PNG_MAGIC)


def test_seconds_under_one_are_labelled_as_decimals(tmp_path):
    from matplotlib.figure import Figure

    import torchrl_elm.plots as plots

    fast = Curve("lrf", frames=np.array([260, 520]), seconds=np.array([0.2, 0.45]),
                 metrics={"return_mean": np.array([8.0, 10.0])})
    fig = Figure()
    ax = fig.add_subplot()
    plots._draw(ax, {"lrf": [fast]}, "seconds", "return_mean")
    labels = [t.get_text() for t in ax.get_xticklabels(minor=True) + ax.get_xticklabels() if t.get_text()]
    assert "0.2" in labels and "0.3" in labels, labels
    assert not any("e" in label for label in labels), labels  # no 2e−01


def test_bad_curves_and_arguments():
    with pytest.raises(ValueError, match="one value per evaluation"):
        Curve("a", frames=np.array([1, 2]), seconds=np.array([1.0]), metrics={"return_mean": np.array([1.0, 2.0])})
    with pytest.raises(ValueError, match="no evaluations"):
        Curve("a", frames=np.array([]), seconds=np.array([]), metrics={})
    curve = Curve("a", frames=np.array([1]), seconds=np.array([1.0]), metrics={"return_mean": np.array([1.0])})
    with pytest.raises(ValueError, match="x must be one of .* got 'steps'"):
        plot_curves([curve], "unused.png", x="steps")
    with pytest.raises(ValueError, match="no run folders"):
        plot_runs([], "unused.png")


def test_folders_that_are_not_runs_or_have_no_evaluations(runs, tmp_path):
    with pytest.raises(FileNotFoundError, match="no such run folder"):
        read_run(tmp_path / "missing")
    with pytest.raises(ValueError, match="is not a run folder: no config.yaml"):
        read_run(tmp_path)
    no_logs = tmp_path / "no_logs"  # what --logger none leaves
    no_logs.mkdir()
    shutil.copy(runs / "cartpole0" / "config.yaml", no_logs / "config.yaml")
    with pytest.raises(ValueError, match="has no evaluation logs: expected one CSV logger folder"):
        read_run(no_logs)
    no_eval = tmp_path / "no_eval"
    shutil.copytree(runs / "cartpole0", no_eval)
    shutil.move(no_eval / "logs" / "cartpole0", no_eval / "logs" / "renamed")  # any one logs/* folder is read
    assert read_run(no_eval).frames.tolist() == EVAL_FRAMES
    (no_eval / "logs" / "renamed" / "scalars" / "eval" / "return_mean.csv").unlink()
    with pytest.raises(ValueError, match="no eval/return_mean.csv"):
        read_run(no_eval)


def test_cli_plot_and_its_errors(runs, tmp_path, capsys):
    out = tmp_path / "curves.png"
    assert main(["plot", str(runs / "cartpole0"), str(runs / "cartpole1"), "--out", str(out), "--x", "seconds"]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    assert out.read_bytes().startswith(PNG_MAGIC)
    assert main(["plot", str(tmp_path), "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert "is not a run folder" in err and len(err.splitlines()) == 1
    with pytest.raises(SystemExit) as info:
        main(["plot", str(runs / "cartpole0"), "--x", "steps"])
    assert info.value.code == 2


def test_a_model_keeps_its_colour_in_every_row_of_panels(tmp_path, monkeypatch):
    import torchrl_elm.plots as plots

    seen = []
    real = plots._draw
    monkeypatch.setattr(plots, "_draw", lambda ax, groups, axis, metric, title=None, colors=None: (
        seen.append({label: colors[label] for label in groups}), real(ax, groups, axis, metric, title, colors)))

    def curve(label):
        return Curve(label, frames=np.array([1, 2]), seconds=np.array([1.0, 2.0]),
                     metrics={"return_mean": np.array([0.0, 1.0])})

    plots.plot_panels({"maze": [curve("helm"), curve("dqn")], "sorting": [curve("dqn"), curve("lrf")]},
                      tmp_path / "p.png")
    dqn_colours = {colours["dqn"] for colours in seen}
    assert len(dqn_colours) == 1 and seen[-1]["lrf"] not in dqn_colours | {seen[0]["helm"]}
