"""The recipes: every config loads and names a real env and model; tiny runs finish; the table is right."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium
import pytest

from tests.scripts import load_recipe_script
from torchrl_elm.config import load_config
from torchrl_elm.models import MODELS

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "torchrl_elm" / "recipes").glob("*.yaml"))

TINY = ["frames=120", "frames_per_batch=40", "init_random_frames=40", "encoder_fit_frames=40",
        "eval_interval=80", "eval_episodes=2", "bellman_iterations=2", "progress=false", "logger=none",
        "stop_on_solve=false"]


def test_there_is_a_recipe_per_thesis_experiment():
    names = {p.stem for p in CONFIGS}
    for task in ("maze", "target_reach", "slide_puzzle", "object_sorting", "rock_paper_scissors"):
        assert {f"{task}_helm", f"{task}_lrf"} <= names, task
    assert {"maze_elm", "cartpole_elm", "object_sorting_chelm", "rock_paper_scissors_chelm"} <= names
    assert {f"{task}_dqn" for task in _tasks()} <= names  # the baseline for every task


def _task(path: Path) -> str:
    return path.stem.rsplit("_", 1)[0]


def _tasks() -> list[str]:
    return sorted({_task(p) for p in CONFIGS})


@pytest.mark.parametrize("task", _tasks())
def test_every_model_of_a_task_meets_one_protocol(task):
    """Same env settings, images, threshold and evaluation schedule for the ELM models and DQN (BENCHMARKS.md).

    ``standardize``, ``blur_sigma``, ``grayscale`` and ``median_color_distance`` are left out: they shape what a model's
    features see of the same rendered frames, as a CNN's learnt filters do for DQN, and each side
    takes the one it learns best from (recipes/README.md, *Blurred frames* and *Full difficulty*).
    """
    def protocol(cfg):
        return (cfg.env, cfg.env_kwargs, cfg.from_pixels, cfg.image_size, cfg.frame_stack,
                cfg.threshold, cfg.eval_first, cfg.eval_interval, cfg.eval_episodes, cfg.eval_fresh_seeds, cfg.stop_on_solve,
                cfg.stop_streak)

    protocols = {p.stem: protocol(load_config(p)) for p in CONFIGS if _task(p) == task}
    assert len(set(map(repr, protocols.values()))) == 1, protocols


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_config_loads_and_names_env_and_model(path):
    import envs  # noqa: F401  (registers the project's ids)

    cfg = load_config(path)
    gymnasium.spec(cfg.env)  # raises for an unknown id
    assert cfg.model in MODELS
    assert path.stem.endswith("_" + cfg.model)
    assert cfg.stop_on_solve and cfg.stop_streak == 3  # one stopping protocol for every recipe
    assert cfg.eval_first == 250  # a geometric start: the schedule does not decide the result
    assert cfg.threads == 1


@pytest.mark.parametrize("name,model_kwargs", [
    ("maze_helm", ["model_kwargs.hidden_sizes=[16]", "model_kwargs.num_features=32"]),
    ("rock_paper_scissors_lrf", ["model_kwargs.num_maps=2"]),
    ("target_reach_any_kpelm", ["model_kwargs.num_maps=2", "model_kwargs.num_features=32"]),
    ("target_reach_any_chelm", ["model_kwargs.keypoints.num_maps=2", "model_kwargs.helm.hidden_sizes=[8]",
                                "model_kwargs.helm.num_features=16"]),
    ("cartpole_elm", ["model_kwargs.num_features=16"]),
    ("maze_dqn", ["model_kwargs.channels=[4]", "model_kwargs.kernel_sizes=[3]", "model_kwargs.strides=[2]",
                  "model_kwargs.hidden=[8]", "updates_per_batch=2", "batch_size=8"]),
])
def test_tiny_run_writes_summary(tmp_path, name, model_kwargs):
    from torchrl_elm.train import train

    cfg = load_config(ROOT / "torchrl_elm" / "recipes" / f"{name}.yaml",
                      [*TINY, *model_kwargs, f"out={tmp_path}"])
    summary = train(cfg)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["frames"] == summary["frames"] == 120
    assert on_disk["threshold"] == summary["threshold"] is not None


def test_table_counts_solved_seeds_and_medians():
    rr = load_recipe_script("run_recipes")
    runs = [
        {"seed": 0, "threshold": 0.9, "solve_frames": 2000, "solve_seconds": 10.0, "eval_return_mean": 1.0,
         "eval_success_rate": 1.0, "wall_seconds": 12.0},
        {"seed": 1, "threshold": 0.9, "solve_frames": 4000, "solve_seconds": 30.0, "eval_return_mean": 0.9,
         "eval_success_rate": 0.9, "wall_seconds": 35.0},
        {"seed": 2, "threshold": 0.9, "solve_frames": 3000, "solve_seconds": 20.0, "eval_return_mean": 1.0,
         "eval_success_rate": 1.0, "wall_seconds": 25.0},
        {"seed": 3, "threshold": 0.9, "solve_frames": None, "solve_seconds": None, "eval_return_mean": 0.5,
         "eval_success_rate": 0.5, "wall_seconds": 90.0},
        {"seed": 4, "error": "exit code 1", "wall_seconds": 1.0},
    ]
    row = rr.build_row("maze_helm", runs, pretrain_seconds=2.0, frame_budget=12000)
    assert row["solved"] == 3 and row["seeds"] == 5 and row["failed_runs"] == 1
    assert row["median_solve_seconds"] == pytest.approx(22.0)  # median(10, 30, 20) + 2 s pretraining
    assert row["median_solve_frames"] == 3000
    assert row["return_mean"] == pytest.approx(0.85)
    assert row["success_mean"] == pytest.approx(0.85)
    assert row["threshold"] == 0.9
    table = rr.format_table([row], {"date": "d", "jobs": 2, "command": "c",
                                    "machine": {"cpu": "x", "cores": 2, "torch": "t", "python": "p"}})
    assert "| maze_helm | 0.9 | 12000 | 3/5 (1 crashed) | 22.0" in table
    empty = rr.build_row("none", [runs[3]], frame_budget=10)
    assert empty["solved"] == 0 and empty["median_solve_seconds"] is None
    assert "| none | 0.9 | 10 | 0/1 | – | – |" in rr.format_table([empty], {"date": "d", "jobs": 1, "command": "c",
                                                                          "machine": {"cpu": "x", "cores": 2,
                                                                                      "torch": "t", "python": "p"}})


def test_mean_ci():
    rr = load_recipe_script("run_recipes")
    m, h = rr.mean_ci([1.0, 1.0, 1.0])
    assert m == 1.0 and h == 0.0
    m, h = rr.mean_ci([0.0, 2.0])
    assert m == 1.0 and h == pytest.approx(12.706 * 2 ** 0.5 / 2 ** 0.5)


def test_resume_collects_existing_runs(tmp_path):
    rr = load_recipe_script("run_recipes")
    run_dir = tmp_path / "maze_helm" / "s3"
    run_dir.mkdir(parents=True)
    (run_dir / "summary.json").write_text(json.dumps({"seed": 3, "solve_frames": 5000, "solve_seconds": 9.0}))
    (run_dir / "wall_seconds.txt").write_text("12.5")
    r = rr.run_one("maze_helm", 3, tmp_path, [], resume=True)
    assert r["resumed"] and r["solve_frames"] == 5000 and r["wall_seconds"] == 12.5
