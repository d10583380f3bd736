"""Runs the shipped recipes (``torchrl_elm/recipes``) for several seeds and tabulates time to threshold.

    python recipes/run_recipes.py                       # every recipe, seeds 0-4, 2 at a time
    python recipes/run_recipes.py maze_helm cartpole_elm --seeds 0 1 2 --jobs 1

Each run is a subprocess ``python -m torchrl_elm train --config torchrl_elm/recipes/NAME.yaml
--seed S --out OUT/NAME/sS`` (at most ``--jobs`` at once; every run uses one torch thread, the
recipes' ``threads: 1`` default). A recipe whose ``model_kwargs.trunk`` names a missing file
under ``results/trunks/`` gets it built first by ``recipes/pretrain_trunk.py``; that time is
recorded and added to every run's time to threshold (pre-training counts, BENCHMARKS.md).

Writes ``OUT/NAME.json`` (config path, every run's summary) and ``OUT/table.md`` (one row per
recipe: threshold, frame budget, seeds solved, median time to threshold in seconds and frames
over the solved seeds, final greedy return mean ± 95% CI over seeds, final success rate), with
the machine, date and command. One line is printed per finished run.

To compare models side by side (a task's models and the DQN baseline, interleaved, with decision
latency, Q* error and peak memory) use ``torchrl-elm bench``; this script shares its child-run,
trunk and statistics code (``torchrl_elm.bench``).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import logging
import math
import os
import platform
import shlex
import statistics
import sys
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's torchrl_elm when run as a script

from torchrl_elm.bench.plan import available, load_recipe  # noqa: E402
from torchrl_elm.bench.processes import run_measured, train_command  # noqa: E402
from torchrl_elm.bench.stats import mean_ci  # noqa: E402
from torchrl_elm.bench.trunks import ensure_trunk as build_trunk  # noqa: E402
from torchrl_elm.config import load_config  # noqa: E402
from torchrl_elm.machine import cpu_model  # noqa: E402
from torchrl_elm.recipes import RECIPES  # noqa: E402

CONFIGS = RECIPES


def recipe_names() -> list[str]:
    return available(CONFIGS)


def ensure_trunk(config: Path) -> float:
    """Builds the recipe's pretrained trunk if it is missing; returns the pretraining seconds (0 without one)."""
    return build_trunk(load_recipe(config.stem, config.parent).trunk, root=ROOT)


def _load_run(run_dir: Path) -> dict[str, Any]:
    summary = json.loads((run_dir / "summary.json").read_text())
    wall = run_dir / "wall_seconds.txt"
    if wall.is_file():
        summary["wall_seconds"] = float(wall.read_text())
    return summary


def run_one(name: str, seed: int, out: Path, extra: list[str], resume: bool = False) -> dict[str, Any]:
    """One training subprocess; returns its summary (or an ``error`` record), with its wall time and peak RSS.

    With ``resume``, a run folder that already holds a ``summary.json`` is collected, not rerun.
    """
    run_dir = out / name / f"s{seed}"
    if resume and (run_dir / "summary.json").is_file():
        return _load_run(run_dir) | {"resumed": True}
    cmd = train_command(CONFIGS / f"{name}.yaml", seed, run_dir, extra)
    measured = run_measured(cmd, cwd=ROOT, log_path=run_dir / "stdout.log")
    summary_file = run_dir / "summary.json"
    if measured.exit_code != 0 or not summary_file.is_file():
        return {"seed": seed, "error": f"exit code {measured.exit_code}, see {run_dir / 'stdout.log'}",
                "wall_seconds": measured.wall_seconds}
    (run_dir / "wall_seconds.txt").write_text(f"{measured.wall_seconds:.3f}")
    return _load_run(run_dir) | {"peak_rss_mb": measured.peak_rss_mb}


def build_row(name: str, runs: list[dict[str, Any]], pretrain_seconds: float = 0.0,
              frame_budget: int | None = None) -> dict[str, Any]:
    """Aggregates one recipe's runs into a table row (medians over the solved seeds only)."""
    ok = [r for r in runs if "error" not in r]
    solved = [r for r in ok if r.get("solve_frames") is not None]
    returns = [float(r["eval_return_mean"]) for r in ok]
    success = [float(r["eval_success_rate"]) for r in ok if r.get("eval_success_rate") is not None]
    ret_mean, ret_ci = mean_ci(returns)
    thresholds = {r.get("threshold") for r in ok}
    return {
        "recipe": name,
        "threshold": thresholds.pop() if len(thresholds) == 1 else None,
        "frames": frame_budget,
        "seeds": len(runs),
        "failed_runs": len(runs) - len(ok),
        "solved": len(solved),
        "median_solve_seconds": (statistics.median(float(r["solve_seconds"]) + pretrain_seconds for r in solved)
                                 if solved else None),
        "median_solve_frames": statistics.median(int(r["solve_frames"]) for r in solved) if solved else None,
        "pretrain_seconds": pretrain_seconds,
        "return_mean": ret_mean,
        "return_ci95": ret_ci,
        "success_mean": statistics.fmean(success) if success else None,
        "median_wall_seconds": statistics.median(float(r["wall_seconds"]) for r in runs if "wall_seconds" in r)
        if any("wall_seconds" in r for r in runs) else None,
    }


def _fmt(value: Any, spec: str = ".1f") -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return format(value, spec)


def machine() -> dict[str, Any]:
    import torch

    return {"cpu": cpu_model(), "cores": os.cpu_count(), "torch": torch.__version__, "python": platform.python_version()}


def format_table(rows: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    m = meta["machine"]
    lines = [
        f"Measured {meta['date']} on {m['cpu']} ({m['cores']} cores), torch {m['torch']}, "
        f"1 torch thread per run, {meta['jobs']} runs at a time.",
        "",
        f"Command: `{meta['command']}`",
        "",
        "| recipe | threshold | frame budget | seeds solved | median s to threshold | median frames to threshold "
        "| final eval return (mean ± 95% CI) | final success rate | median run wall s |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        pre = f" (incl. {r['pretrain_seconds']:.1f} s pretraining)" if r.get("pretrain_seconds") else ""
        lines.append(
            f"| {r['recipe']} | {_fmt(r['threshold'], 'g')} | {_fmt(r['frames'], 'd')} "
            f"| {r['solved']}/{r['seeds']}{' (' + str(r['failed_runs']) + ' crashed)' if r['failed_runs'] else ''} "
            f"| {_fmt(r['median_solve_seconds'])}{pre} | {_fmt(r['median_solve_frames'], '.0f')} "
            f"| {_fmt(r['return_mean'], '.2f')} ± {_fmt(r['return_ci95'], '.2f')} "
            f"| {_fmt(r['success_mean'], '.2f')} | {_fmt(r['median_wall_seconds'])} |"
        )
    lines.append("")
    lines.append("Median times and frames are over the solved seeds only; time to threshold is training wall "
                 "time (warm-up, encoder fit and pre-training included, evaluation excluded). Final return and "
                 "success are each seed's final greedy evaluation on held-out seeds (after training stopped), "
                 "averaged over seeds.")
    return "\n".join(lines) + "\n"


def _frame_budget(name: str) -> int:
    return load_config(CONFIGS / f"{name}.yaml").frames


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("names", nargs="*", help="recipe names (default: every shipped recipe)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time (one core each)")
    parser.add_argument("--out", default="results/recipes")
    parser.add_argument("--resume", action="store_true",
                        help="collect runs that already have a summary.json in --out instead of rerunning them")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="extra config override for every run")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    names = args.names or recipe_names()
    unknown = [n for n in names if not (CONFIGS / f"{n}.yaml").is_file()]
    if unknown:
        parser.error(f"unknown recipe(s) {unknown}; known: {recipe_names()}")
    out = Path(args.out)
    if not out.is_absolute():
        out = ROOT / out
    out.mkdir(parents=True, exist_ok=True)
    pretrain = {n: ensure_trunk(CONFIGS / f"{n}.yaml") for n in names}
    results: dict[str, list[dict[str, Any]]] = {n: [] for n in names}
    jobs = [(n, s) for n in names for s in args.seeds]
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = {pool.submit(run_one, n, s, out, args.overrides, args.resume): (n, s) for n, s in jobs}
        for fut in as_completed(futures):
            n, s = futures[fut]
            r = fut.result()
            results[n].append(r)
            if r.get("resumed"):
                print(f"{n} seed {s}: collected from {out / n / f's{s}'}", flush=True)
            elif "error" in r:
                print(f"{n} seed {s}: ERROR {r['error']}", flush=True)
            else:
                solved = (f"solved at {r['solve_frames']} frames, {r['solve_seconds'] + pretrain[n]:.1f} s"
                          if r.get("solve_frames") is not None else "not solved")
                print(f"{n} seed {s}: {solved}; final return {r['eval_return_mean']:.2f}, success "
                      f"{r['eval_success_rate']}, {r['frames']} frames, wall {r['wall_seconds']:.1f} s", flush=True)
    meta = {
        "date": _dt.datetime.now().strftime("%Y-%m-%d %H:%M"),
        "machine": machine(),
        "jobs": args.jobs,
        "command": " ".join(["python", "recipes/run_recipes.py", *map(shlex.quote, (argv if argv is not None else sys.argv[1:]))]),
    }
    rows = []
    for n in names:
        runs = sorted(results[n], key=lambda r: r["seed"])
        row = build_row(n, runs, pretrain[n], _frame_budget(n))
        rows.append(row)
        (out / f"{n}.json").write_text(json.dumps({"recipe": n, "config": f"torchrl_elm/recipes/{n}.yaml",
                                                    "meta": meta, "row": row, "runs": runs}, indent=2))
    # Keep rows of recipes measured earlier (not in this invocation) in the table.
    for f in sorted(out.glob("*.json")):
        if f.stem not in names and (CONFIGS / f"{f.stem}.yaml").is_file():
            try:
                rows.append(json.loads(f.read_text())["row"] | {"recipe": f.stem})
            except (KeyError, json.JSONDecodeError):
                pass
    rows.sort(key=lambda r: r["recipe"])
    table = format_table(rows, meta)
    (out / "table.md").write_text(table)
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
