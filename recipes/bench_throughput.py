"""Throughput of the training loop and cost of the closed-form update, measured side by side.

    python recipes/bench_throughput.py --baseline /path/to/older/checkout     # both parts
    python recipes/bench_throughput.py --part loop --recipes maze_helm --num-envs 1 4 16
    python recipes/bench_throughput.py --part solve --features 1024 --replay 10000 500000

Part ``loop``: each recipe trains for ``--frames`` frames (no early stop; its one evaluation is
excluded from training time) in a fresh subprocess with one torch thread, once per
``--num-envs`` value, and — with ``--baseline DIR`` (an older checkout, e.g. a ``git worktree``)
— once by that code, interleaved run by run so that machine noise hits both sides alike. It
reports frames/s over the whole training time (random warm-up and encoder fit included) and over
the loop after the warm-up, and where the time goes (``summary.json``'s ``seconds``: warm-up,
collection = env steps + policy, store = encoding ``s′`` + replay + Gram, solve; the encoder's
own forward time overlaps the others and is shown apart).

Part ``solve``: for each replay size N and feature count L, a fresh subprocess fills a
:class:`~torchrl_elm.gram_replay.GramTrackedReplay` with N synthetic transitions (4 actions) and
times one update as training does it — store a 1,000-transition batch (its Gram in, the evicted
rows' out) and a 10-round fitted-Q solve on the kept Gram — next to the old path, which rebuilt
the Gram from the whole replay (only where N·L² is small enough to finish), plus the process's
peak RSS.

Part ``long``: the per-solve cost on real training data as the replay grows — one recipe trained
for ``--long-frames`` frames with every transition kept, with a fixed number of fitted-Q rounds
and with ``bellman_tol``; the update seconds and rounds of each solve from the CSV logs.

Writes ``--out`` (default ``recipes/results/bench_throughput.json``, committed) and prints Markdown tables.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run_recipes (trunk pre-training) and the machine record

from recipes.run_recipes import CONFIGS, ensure_trunk  # noqa: E402
from torchrl_elm.config import load_config  # noqa: E402
from torchrl_elm.learners import warmup_frames  # noqa: E402
from torchrl_elm.machine import machine_info  # noqa: E402

BATCH = 1000
ACTIONS = 4
REBUILD_LIMIT = 1.2e11  # N·L² above which the old full rebuild is not timed (it would take minutes)
MEMORY_LIMIT = 8e9  # bytes of features (s and s′, float32) a solve configuration may hold


# ---------------------------------------------------------------------------------- loop part
def _train_command(recipe: str, frames: int, num_envs: int | None, out: str, code: Path = ROOT,
                   launcher: tuple[str, ...] = ()) -> list[str]:
    """The recipe as ``code`` has it (a baseline runs its own config), with the bench's budget;
    ``launcher`` goes between the interpreter and ``-m torchrl_elm`` (e.g. ``-m torch.distributed.run …``)."""
    import yaml

    shipped = code / "torchrl_elm" / "recipes"  # an older checkout kept them in recipes/configs
    path = (shipped if shipped.is_dir() else code / "recipes" / "configs") / f"{recipe}.yaml"
    config = yaml.safe_load(path.read_text())
    cmd = [sys.executable, *launcher, "-m", "torchrl_elm", "train", "--config", str(path),
           "--out", out, "--set", f"frames={frames}", "--set", "stop_on_solve=false",
           "--set", f"eval_interval={10 * frames}", "--set", "progress=false", "--set", "logger=none",
           "--set", "threads=1"]
    if num_envs is not None:  # this checkout (a baseline predates num_envs and checkpoints)
        per_batch = config.get("frames_per_batch", 500)
        cmd += ["--set", f"num_envs={num_envs}", "--set", f"frames_per_batch={-(-per_batch // num_envs) * num_envs}",
                "--set", "checkpoint_every=0"]
    return cmd


def run_loop(recipe: str, frames: int, num_envs: int | None, code: Path, *, launcher: tuple[str, ...] = (),
             sets: tuple[str, ...] = ()) -> dict[str, Any]:
    """One training run of ``recipe`` by the checkout ``code`` (with ``--set`` ``sets`` and
    ``launcher``, see :func:`_train_command`); its summary plus frames/s."""
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "PYTHONPATH": str(code), "OMP_NUM_THREADS": "1"}
        cmd = _train_command(recipe, frames, num_envs, tmp, code, launcher) + [a for v in sets for a in ("--set", v)]
        proc = subprocess.run(cmd, cwd=code, env=env, capture_output=True, text=True)
        if proc.returncode:
            raise RuntimeError(f"{recipe} (num_envs={num_envs}, {code}) failed:\n{proc.stderr[-2000:]}")
        summary = json.loads((Path(tmp) / "summary.json").read_text())
    seconds = summary.get("seconds", {})
    row = {"recipe": recipe, "code": str(code), "num_envs": num_envs, "frames": summary["frames"],
           "train_seconds": summary["train_seconds"], "fps": summary["frames"] / summary["train_seconds"],
           "seconds": seconds}
    loop = sum(seconds.get(k, 0.0) for k in ("collect", "store", "solve"))
    if loop:
        warm = _warmup_frames(recipe, num_envs or 1)
        row["loop_fps"] = (summary["frames"] - warm) / loop
    return row


def _warmup_frames(recipe: str, num_envs: int) -> int:
    """The run's warm-up frames, as the training loop counts them."""
    return warmup_frames(load_config(CONFIGS / f"{recipe}.yaml", [f"num_envs={num_envs}"]))


# --------------------------------------------------------------------------------- solve part
def synthetic_replay(n: int, features: int, rounds: int, storage=None):
    """A :class:`~torchrl_elm.gram_replay.GramTrackedReplay` (on ``storage``, default in memory)
    filled with ``n`` synthetic transitions of ``features`` features and solved once: ``(loss,
    replay, batch, fill_seconds)``, ``batch(rows)`` drawing more transitions."""
    import torch
    from tensordict import TensorDict
    from torchrl.data import OneHot
    from torchrl.modules import QValueActor

    from torchrl_elm.gram_replay import GramTrackedReplay
    from torchrl_elm.modules import LstsqHead
    from torchrl_elm.objectives import LstsqQLoss

    torch.set_num_threads(1)
    g = torch.Generator().manual_seed(0)
    head = LstsqHead(in_features=features, out_features=ACTIONS, per_output=True, ridge=1e-3)
    net = QValueActor(head, spec=OneHot(ACTIONS))  # the features are the observations here
    loss = LstsqQLoss(net, gamma=0.95, bellman_iterations=rounds)

    def batch(rows: int) -> TensorDict:
        action = torch.randint(0, ACTIONS, (rows,), generator=g)
        done = torch.rand(rows, 1, generator=g) < 0.05
        return TensorDict({
            "hidden": torch.rand(rows, features, generator=g) * 2 - 1,
            "action": torch.nn.functional.one_hot(action, ACTIONS).bool(),
            "next": {"hidden": torch.rand(rows, features, generator=g) * 2 - 1,
                     "reward": torch.randn(rows, 1, generator=g), "done": done, "terminated": done},
        }, batch_size=[rows])

    replay = GramTrackedReplay(loss, capacity=n, storage=storage)
    tic = time.perf_counter()
    for start in range(0, n, 20_000):
        replay.extend(batch(min(20_000, n - start)))
    fill = time.perf_counter() - tic
    loss.solve_(replay.contents(), gram_kept=True)  # the previous solve the update warm-starts from
    return loss, replay, batch, fill


def solve_case(n: int, features: int, rounds: int) -> dict[str, Any]:
    """Runs in a subprocess: one tracked update and (if cheap enough) one rebuild at (N, L)."""
    import resource

    loss, replay, batch, fill = synthetic_replay(n, features, rounds)
    new = batch(BATCH)
    tic = time.perf_counter()
    replay.extend(new)
    store = time.perf_counter() - tic
    tic = time.perf_counter()
    loss.solve_(replay.contents(), gram_kept=True)
    solve = time.perf_counter() - tic
    tic = time.perf_counter()
    loss.head.solve_()  # the factor is cached: one round's linear algebra without the targets
    round_solve = time.perf_counter() - tic
    row = {"n": n, "features": features, "rounds": rounds, "fill_seconds": fill, "store_seconds": store,
           "solve_seconds": solve, "update_seconds": store + solve, "round_triangular_seconds": round_solve}
    if n * features**2 <= REBUILD_LIMIT:
        tic = time.perf_counter()
        loss.solve_(replay.contents())  # the old path: statistics rebuilt from the whole replay
        row["rebuild_update_seconds"] = time.perf_counter() - tic
    row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return row


def run_solve(n: int, features: int, rounds: int) -> dict[str, Any]:
    code = (f"import json, sys; sys.path.insert(0, {str(ROOT)!r}); from recipes.bench_throughput import solve_case; "
            f"print(json.dumps(solve_case({n}, {features}, {rounds})))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "OMP_NUM_THREADS": "1"})
    if proc.returncode:
        raise RuntimeError(f"solve case N={n} L={features} failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------------------------- long part
def _read_csv(path: Path) -> dict[int, float]:
    rows = [line.split(",") for line in path.read_text().splitlines() if line and line[0].isdigit()]
    return {int(float(step)): float(value) for step, value in rows}


def run_long(recipe: str, frames: int, num_envs: int, tol: float | None) -> dict[str, Any]:
    """Trains ``recipe`` for ``frames`` frames (replay = every frame); per-solve seconds and rounds."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = _train_command(recipe, frames, num_envs, tmp)
        cmd[cmd.index("logger=none")] = "logger=csv"
        cmd += ["--set", f"buffer_size={frames}", "--set", f"bellman_tol={'null' if tol is None else tol}"]
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True,
                              env={**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"})
        if proc.returncode:
            raise RuntimeError(f"long run of {recipe} failed:\n{proc.stderr[-2000:]}")
        scalars = next(Path(tmp, "logs").glob("*/scalars"))
        update = _read_csv(scalars / "time" / "update_seconds.csv")
        rounds = _read_csv(scalars / "train" / "bellman_rounds.csv")
        summary = json.loads(Path(tmp, "summary.json").read_text())
    return {"recipe": recipe, "frames": summary["frames"], "num_envs": num_envs, "bellman_tol": tol,
            "train_seconds": summary["train_seconds"], "eval_return_mean": summary["eval_return_mean"],
            "solves": [{"replay": step, "update_seconds": update[step], "rounds": rounds.get(step)}
                       for step in sorted(update)]}


def long_table(runs: list[dict[str, Any]], points: tuple[int, ...] = (10_000, 50_000, 100_000, 200_000)) -> str:
    lines = ["| bellman_tol | replay N | update s | fitted-Q rounds |", "|---|---:|---:|---:|"]
    for run in runs:
        for point in points:
            near = [s for s in run["solves"] if s["replay"] >= point][:3]  # three solves from N on
            if not near:
                continue
            seconds = sum(s["update_seconds"] for s in near) / len(near)
            rounds = sum(s["rounds"] or 0 for s in near) / len(near)
            lines.append(f"| {run['bellman_tol']} | {near[0]['replay']} | {seconds:.3f} | {rounds:.1f} |")
    return "\n".join(lines)


# ------------------------------------------------------------------------------------ tables
def loop_table(rows: list[dict[str, Any]]) -> str:
    lines = ["| recipe | code | num_envs | frames | train s | frames/s | loop frames/s (after warm-up) | "
             "warm-up s | collect s | store s | solve s | encoder s |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        s = r["seconds"]
        cells = [f"{s[k]:.2f}" if k in s else "–" for k in ("warm_up", "collect", "store", "solve", "encode")]
        loop = f"{r['loop_fps']:.0f}" if "loop_fps" in r else "–"
        lines.append(f"| {r['recipe']} | {r['label']} | {r['num_envs'] or 1} | {r['frames']} | "
                     f"{r['train_seconds']:.2f} | {r['fps']:.0f} | {loop} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def solve_table(rows: list[dict[str, Any]]) -> str:
    lines = ["| L | N | update s (store + solve) | of which store s | rebuild update s (old path) | peak RSS MB |",
             "|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        rebuild = f"{r['rebuild_update_seconds']:.2f}" if "rebuild_update_seconds" in r else "–"
        lines.append(f"| {r['features']} | {r['n']} | {r['update_seconds']:.3f} | {r['store_seconds']:.3f} | "
                     f"{rebuild} | {r['peak_rss_mb']:.0f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--part", choices=("loop", "solve", "long", "all"), default="all")
    parser.add_argument("--recipes", nargs="+", default=["maze_elm", "maze_helm", "maze_lrf", "object_sorting_chelm"])
    parser.add_argument("--num-envs", type=int, nargs="+", default=[1, 4, 16])
    parser.add_argument("--frames", type=int, default=12_000)
    parser.add_argument("--baseline", type=Path, help="an older checkout to run the same recipes with (num_envs=1)")
    parser.add_argument("--replay", type=int, nargs="+", default=[10_000, 50_000, 100_000, 500_000])
    parser.add_argument("--features", type=int, nargs="+", default=[512, 1024, 2048, 4096])
    parser.add_argument("--rounds", type=int, default=10, help="fitted-Q rounds per solve (the recipes use 10)")
    parser.add_argument("--long-recipe", default="maze_helm")
    parser.add_argument("--long-frames", type=int, default=100_000)
    parser.add_argument("--long-num-envs", type=int, default=8)
    parser.add_argument("--long-tol", type=float, default=1e-3)
    parser.add_argument("--out", type=Path, default=ROOT / "recipes" / "results" / "bench_throughput.json")
    args = parser.parse_args(argv)

    result: dict[str, Any] = {"machine": machine_info(), "command": " ".join(sys.argv),
                              "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    if args.part in ("loop", "all"):
        rows = []
        for recipe in args.recipes:
            ensure_trunk(CONFIGS / f"{recipe}.yaml")
            variants = [(n, ROOT, "this") for n in args.num_envs]
            if args.baseline is not None:
                variants.insert(1, (None, args.baseline.resolve(), "baseline"))
            for num_envs, code, label in variants:  # interleaved: new, old, new, new …
                row = run_loop(recipe, args.frames, num_envs, code) | {"label": label}
                rows.append(row)
                print(f"{recipe} {label} num_envs={num_envs or 1}: {row['fps']:.0f} frames/s", flush=True)
        result["loop"] = rows
        print(loop_table(rows))
    if args.part in ("solve", "all"):
        rows = []
        for features in args.features:
            for n in args.replay:
                if 8 * n * features > MEMORY_LIMIT:
                    continue
                row = run_solve(n, features, args.rounds)
                rows.append(row)
                print(f"L={features} N={n}: update {row['update_seconds']:.3f} s", flush=True)
        result["solve"] = rows
        print(solve_table(rows))
    if args.part in ("long", "all"):
        runs = [run_long(args.long_recipe, args.long_frames, args.long_num_envs, tol) for tol in (None, args.long_tol)]
        for run in runs:
            print(f"{run['recipe']} bellman_tol={run['bellman_tol']}: {run['train_seconds']:.1f} s", flush=True)
        result["long"] = runs
        print(long_table(runs))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
