"""Does ``torchrl-elm train --env E --model M`` learn without ``--config``? Runs the line, seeds × pairs.

    python recipes/check_defaults.py --seeds 0-4            # every thesis env with every ELM model
    python recipes/check_defaults.py --pairs torchrl_elm/Maze-v0:helm torchrl_elm/Maze-v0:chelm --seeds 0-4
    python recipes/check_defaults.py --out results/defaults --resume     # keep finished runs
    python recipes/check_defaults.py --pairs torchrl_elm/SlidePuzzle-v0:helm --rescore-episodes 100

Each run is the line a new user types — ``python -m torchrl_elm train --env E --model M --seed S
--out DIR`` plus ``--set progress=false --set threads=1`` — so a pair with a shipped recipe trains
that recipe (the CLI says so on stderr) and any other pair the bare ``TrainConfig`` defaults. A
run passes when its held-out final evaluation reaches the env's threshold. ``--jobs`` runs go at
once, one core each. Writes ``OUT/results.json`` (every run, with its periodic evaluations as
``curve``: frames, training seconds, return and success) and ``OUT/results.md`` (a Markdown
table: seeds passed, held-out return, frames and seconds to threshold, what was trained), and
prints the table.

A run's final evaluation has the run's ``eval_episodes`` (20): near the threshold that decides a
pass by chance. ``--rescore-episodes N`` scores each finished run again on N held-out episodes
(``torchrl-elm eval --checkpoint RUN --episodes N``, saved as ``PAIR/held_out_N/sS.json``) and adds
their mean to the table; the pass still counts the run's own final evaluation.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's torchrl_elm when run as a script

from torchrl_elm.atomic_files import write_text_atomic  # noqa: E402
from torchrl_elm.bench.curves import curve_record  # noqa: E402
from torchrl_elm.bench.plan import parse_seeds  # noqa: E402
from torchrl_elm.bench.processes import run_measured  # noqa: E402
from torchrl_elm.machine import machine_info  # noqa: E402
from torchrl_elm.models import MODELS  # noqa: E402
from torchrl_elm.recipes import default_recipe  # noqa: E402

THESIS_ENVS = ("Maze-v0", "SlidePuzzle-v0", "TargetReach-v0", "ObjectSorting-v0", "RockPaperScissors-v0")
DEFAULT_PAIRS = [f"torchrl_elm/{env}:{model}" for env in THESIS_ENVS for model in MODELS if model != "dqn"]
"""Every thesis env with every ELM model: the pairs the README's ``train --env E --model M`` line promises."""


def run_pair(env: str, model: str, seed: int, out: Path, resume: bool,
             rescore_episodes: int | None = None) -> dict[str, Any]:
    """One ``train --env --model`` run (or its finished folder with ``resume``); its summary's figures
    and periodic evaluations (``curve``, None without evaluation logs), and with ``rescore_episodes``
    its held-out return on that many episodes (:func:`rescore`)."""
    run_dir = out / f"{env.replace('/', '_')}_{model}" / f"s{seed}"
    summary_file = run_dir / "summary.json"
    resumed = resume and summary_file.is_file()
    if not resumed:
        cmd = [sys.executable, "-m", "torchrl_elm", "train", "--env", env, "--model", model, "--seed", str(seed),
               "--out", str(run_dir), "--set", "progress=false", "--set", "threads=1"]
        measured = run_measured(cmd, cwd=ROOT, log_path=run_dir.parent / f"s{seed}.log")
        if measured.exit_code != 0 or not summary_file.is_file():
            return {"env": env, "model": model, "seed": seed, "error": f"exit code {measured.exit_code}"}
    s = json.loads(summary_file.read_text())
    passed = s["threshold"] is not None and s["eval_return_mean"] >= s["threshold"]
    row = {"env": env, "model": model, "seed": seed, "recipe": default_recipe(env, model), "passed": passed,
           **{k: s[k] for k in ("eval_return_mean", "eval_success_rate", "threshold", "solve_frames",
                                "solve_seconds", "frames", "train_seconds")}, "curve": curve_record(run_dir)}
    if rescore_episodes:
        scored = rescore(run_dir, rescore_episodes, reuse=resumed)
        row.update(rescore_episodes=rescore_episodes, rescore_return_mean=scored["return_mean"],
                   rescore_success_rate=scored.get("success_rate"))
    return row


def rescore(run_dir: Path, episodes: int, *, reuse: bool) -> dict[str, Any]:
    """``torchrl-elm eval --checkpoint RUN --episodes N``'s result, saved as ``held_out_N/sS.json``
    beside the run (read back when ``reuse`` and it exists: the run was not trained again)."""
    saved = run_dir.parent / f"held_out_{episodes}" / f"{run_dir.name}.json"
    if reuse and saved.is_file():
        return json.loads(saved.read_text())
    cmd = [sys.executable, "-m", "torchrl_elm", "eval", "--checkpoint", str(run_dir), "--episodes", str(episodes)]
    stdout = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True).stdout
    result = json.loads(stdout)  # eval prints one JSON object on stdout (its logs go to stderr)
    saved.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(saved, stdout)
    return result


def table(runs: list[dict[str, Any]]) -> str:
    """One Markdown row per (env, model); a column for the re-scores when the runs have them."""
    episodes = next((r["rescore_episodes"] for r in runs if "rescore_episodes" in r), None)
    extra = (f" on {episodes} episodes (mean) |", " ---: |") if episodes else ("", "")
    lines = ["| env | model | trained | seeds passed | held-out return (mean) | median frames / s to threshold |"
             + extra[0], "| --- | --- | --- | ---: | ---: | ---: |" + extra[1]]
    pairs = dict.fromkeys((r["env"], r["model"]) for r in runs)
    for env, model in pairs:
        rs = [r for r in runs if (r["env"], r["model"]) == (env, model)]
        ok = [r for r in rs if "error" not in r]
        solved = [r for r in ok if r["solve_frames"] is not None]
        med = (f"{statistics.median(r['solve_frames'] for r in solved):,.0f} / "
               f"{statistics.median(r['solve_seconds'] for r in solved):.1f}") if solved else "–"
        ret = f"{statistics.mean(r['eval_return_mean'] for r in ok):.2f}" if ok else "–"
        trained = f"recipe `{ok[0]['recipe']}`" if ok and ok[0]["recipe"] else "bare defaults"
        errors = len(rs) - len(ok)
        passed = f"{sum(r['passed'] for r in ok)}/{len(rs)}" + (f" ({errors} failed)" if errors else "")
        rescored = ""
        if episodes:
            rescored = f" {statistics.mean(r['rescore_return_mean'] for r in ok):.2f} |" if ok else " – |"
        lines.append(f"| {env} | {model} | {trained} | {passed} | {ret} | {med} |{rescored}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", nargs="+", default=DEFAULT_PAIRS, metavar="ENV:MODEL")
    parser.add_argument("--seeds", default="0-4")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "defaults")
    parser.add_argument("--resume", action="store_true", help="keep runs that already have a summary.json")
    parser.add_argument("--rescore-episodes", type=int, default=None, metavar="N",
                        help="score every run again on N held-out episodes (torchrl-elm eval)")
    args = parser.parse_args(argv)
    if args.rescore_episodes is not None and args.rescore_episodes < 1:
        parser.error(f"--rescore-episodes must be >= 1, got {args.rescore_episodes}")
    pairs = [p.rsplit(":", 1) for p in args.pairs]
    work = [(env, model, seed) for seed in parse_seeds(args.seeds) for env, model in pairs]  # seed-major
    with ThreadPoolExecutor(args.jobs) as pool:
        runs = list(pool.map(lambda w: run_pair(*w, args.out, args.resume, args.rescore_episodes), work))
    write_results(args.out, runs, command=sys.argv)
    print(table(runs))
    return 0


def write_results(out: Path, runs: list[dict[str, Any]], command: list[str]) -> None:
    """``out/results.json`` (the machine, the command, every run) and ``out/results.md`` (its table)."""
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "results.json", json.dumps({"machine": machine_info(), "command": command,
                                                        "runs": runs}, indent=1))
    write_text_atomic(out / "results.md", table(runs) + "\n")


if __name__ == "__main__":
    raise SystemExit(main())
