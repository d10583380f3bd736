"""Tunes the DQN baseline: a grid of learning rate × updates per frame × network size, 3 seeds each.

    python recipes/sweep_dqn.py object_sorting maze --seeds 0 1 2 --jobs 2
    python recipes/sweep_dqn.py maze --grid lr=0.0005,0.001 updates_per_batch=12,50 --resume
    python recipes/sweep_dqn.py object_sorting --grid lr=0.001 init_random_frames=260,2000

Any other config key is an axis too (``--grid KEY=V1,V2``): the warm-up, ``init_random_frames``,
was swept so, down to the ELM recipes' first evaluation point (recipes/README.md).

Every setting of the grid is the task's ``<task>_dqn`` recipe with ``--set`` overrides, run by
``recipes/run_recipes.py`` into ``OUT/<task>/<setting>/``. Settings are ranked by their median
time to threshold over **all** seeds (an unsolved seed counts as never: a setting that solves 2
of 3 seeds has the median of 2 solved runs and one infinity), then by held-out return. Writes
``OUT/<task>.json`` (every setting's row) and ``OUT/<task>.md`` (the ranked table); the pick is
what the ``<task>_dqn`` recipe should hold (copy it there by hand: a recipe is reviewed, not
rewritten by a script).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import itertools
import json
import math
import shlex
import statistics
import sys
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
import run_recipes  # noqa: E402  (the recipe runner next to this script)

NETWORKS = {
    "small": ["model_kwargs.channels=[16,32]", "model_kwargs.hidden=[128]"],
    "default": ["model_kwargs.channels=[32,64]", "model_kwargs.hidden=[256]"],
}
"""Network sizes of the grid (both: 5×5/2 then 3×3/2 convs, then one hidden layer)."""
GRID = {"lr": ["0.0005", "0.001"], "updates_per_batch": ["12", "50"], "network": list(NETWORKS)}
"""The default grid: 2 learning rates × 1/16 or 1/4 updates per frame (of 200-frame batches) × 2 sizes."""


def settings(grid: dict[str, list[str]]) -> list[dict[str, str]]:
    """Every combination of the grid's values, in a stable order.

    Examples:
        >>> settings({"lr": ["1", "2"], "network": ["small"]})
        [{'lr': '1', 'network': 'small'}, {'lr': '2', 'network': 'small'}]
    """
    keys = list(grid)
    return [dict(zip(keys, values, strict=True)) for values in itertools.product(*(grid[k] for k in keys))]


def overrides(setting: dict[str, str]) -> list[str]:
    """The ``--set`` items of a setting (``network`` expands to its ``model_kwargs``)."""
    items = []
    for key, value in setting.items():
        items += NETWORKS[value] if key == "network" else [f"{key}={value}"]
    return items


def label(setting: dict[str, str]) -> str:
    return "_".join(f"{k}={v}" for k, v in setting.items())


def median_time_all_seeds(runs: list[dict[str, Any]]) -> float:
    """Median seconds to threshold over every seed, an unsolved or crashed seed counting as infinity."""
    times = [float(r["solve_seconds"]) if r.get("solve_frames") is not None else math.inf for r in runs]
    return statistics.median(times) if times else math.inf


def rank(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows sorted best first: lowest all-seed median time, then highest held-out return."""
    return sorted(rows, key=lambda r: (r["median_seconds_all_seeds"], -r["return_mean"]))


def format_sweep(task: str, rows: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    lines = [f"# DQN sweep: {task}", "", f"Measured {meta['date']} on {meta['machine']['cpu']} "
             f"({meta['machine']['cores']} cores), {meta['jobs']} runs at a time, seeds {meta['seeds']}.", "",
             f"Command: `{meta['command']}`", "",
             "| rank | setting | seeds solved | median s to threshold (all seeds) | median frames (solved) "
             "| held-out return (mean ± 95% CI) | median run wall s |", "|---:|---|---:|---:|---:|---:|---:|"]
    for i, r in enumerate(rows, 1):
        t = r["median_seconds_all_seeds"]
        lines.append(f"| {i} | {r['setting']} | {r['solved']}/{r['seeds']} | {'never' if math.isinf(t) else f'{t:.1f}'} "
                     f"| {run_recipes._fmt(r['median_solve_frames'], '.0f')} "
                     f"| {r['return_mean']:.2f} ± {run_recipes._fmt(r['return_ci95'], '.2f')} "
                     f"| {run_recipes._fmt(r['median_wall_seconds'])} |")
    lines += ["", "Ranked by the median time to threshold over all seeds (unsolved = never), then by the "
              "held-out final return. Time to threshold is training wall time, evaluation excluded."]
    return "\n".join(lines) + "\n"


def sweep(task: str, grid: dict[str, list[str]], seeds: list[int], jobs: int, out: Path, resume: bool,
          extra: list[str]) -> list[dict[str, Any]]:
    """Runs every setting × seed, interleaved (seed 0 of every setting first), ``jobs`` at a time."""
    recipe, grid_settings = f"{task}_dqn", settings(grid)
    order = [(seed, i) for seed in seeds for i in range(len(grid_settings))]
    runs: dict[int, list[dict[str, Any]]] = {i: [] for i in range(len(grid_settings))}

    def one(seed: int, i: int) -> dict[str, Any]:
        folder = out / task / label(grid_settings[i])
        return run_recipes.run_one(recipe, seed, folder, [*overrides(grid_settings[i]), *extra], resume)

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = {pool.submit(one, seed, i): (seed, i) for seed, i in order}
        for fut in as_completed(futures):
            seed, i = futures[fut]
            run = fut.result()
            runs[i].append(run)
            outcome = f"ERROR {run['error']}" if "error" in run else f"solved in {run.get('solve_seconds')} s"
            print(f"{task} {label(grid_settings[i])} seed {seed}: {outcome}", flush=True)
    rows = []
    for i, setting in enumerate(grid_settings):
        ordered = sorted(runs[i], key=lambda r: r["seed"])
        rows.append(run_recipes.build_row(recipe, ordered) | {
            "setting": label(setting), "overrides": overrides(setting),
            "median_seconds_all_seeds": median_time_all_seeds(ordered), "runs": ordered})
    return rank(rows)


def _grid(items: list[str]) -> dict[str, list[str]]:
    grid = dict(GRID)
    for item in items:
        key, _, values = item.partition("=")
        if not values or (key != "network" and "." in key):
            raise SystemExit(f"--grid expects KEY=V1,V2, got {item!r}")
        if key == "network" and not set(values.split(",")) <= set(NETWORKS):
            raise SystemExit(f"network must be among {sorted(NETWORKS)}, got {values!r}")
        grid[key] = values.split(",")
    return grid


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("tasks", nargs="+", help="tasks with a <task>_dqn recipe, e.g. maze object_sorting")
    parser.add_argument("--grid", nargs="*", default=[], metavar="KEY=V1,V2", help="replace one axis of the grid")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default="results/dqn_sweep")
    parser.add_argument("--resume", action="store_true", help="keep the runs already finished in --out")
    parser.add_argument("--set", dest="extra", action="append", default=[], metavar="KEY=VALUE",
                        help="an override for every run (e.g. a frame budget)")
    args = parser.parse_args(argv)
    grid = _grid(args.grid)
    out = Path(args.out)
    out = out if out.is_absolute() else run_recipes.ROOT / out
    for task in args.tasks:
        if not (run_recipes.CONFIGS / f"{task}_dqn.yaml").is_file():
            parser.error(f"no recipe {task}_dqn.yaml in {run_recipes.CONFIGS}")
    meta = {"date": _dt.datetime.now().strftime("%Y-%m-%d %H:%M"), "machine": run_recipes.machine(),
            "jobs": args.jobs, "seeds": args.seeds,
            "command": " ".join(["python", "recipes/sweep_dqn.py", *map(shlex.quote, argv or sys.argv[1:])])}
    for task in args.tasks:
        rows = sweep(task, grid, args.seeds, args.jobs, out, args.resume, args.extra)
        (out / f"{task}.json").write_text(json.dumps({"meta": meta, "grid": grid, "rows": rows}, indent=2))
        (out / f"{task}.md").write_text(format_sweep(task, rows, meta))
        print(format_sweep(task, rows, meta), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
