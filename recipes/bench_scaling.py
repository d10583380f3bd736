"""Scaling: training-loop frames/s over collector processes and torchrun ranks; peak RSS over replay size.

    python recipes/bench_scaling.py                                   # both parts
    python recipes/bench_scaling.py --part loop --collectors 1 2 4 --ranks 1 2 --frames 12000
    python recipes/bench_scaling.py --part memory --replay 10000 100000 1000000 --features 64

Part ``loop``: one recipe (default ``maze_elm``) trains ``--frames`` frames with no early stop,
as ``bench_throughput.py --part loop`` runs it (its helpers, one torch thread per process), once
per ``--collectors`` value K (``collectors=K``, one process) and once per ``--ranks`` value N
(``python -m torch.distributed.run --nproc-per-node N``, one collector per rank). Every cell
trains the same ``frames_per_batch`` (the recipe's, rounded up to a multiple of num_envs ×
max K × max N), so frame counts are comparable. Frames/s over the whole training time (random
warm-up, the workers' start-up and the encoder fit included) and over the loop after the warm-up.

Part ``memory``: for each replay size N and ``replay_storage`` (``memory``, ``memmap``), a fresh
subprocess fills a Gram-tracked replay on ``torchrl_elm.replay_storage.make_storage``'s storage
with N synthetic transitions of ``--features`` features (``bench_throughput.py``'s
:func:`synthetic_replay`) and runs one update; it reports the peak RSS and, at the end, the
resident anonymous and file-backed memory (memmap rows are file pages the kernel can drop).

Writes ``--out`` (default ``recipes/results/bench_scaling.json``) and prints Markdown tables.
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
sys.path.insert(0, str(ROOT))

from recipes.bench_throughput import BATCH, run_loop, synthetic_replay  # noqa: E402
from recipes.run_recipes import CONFIGS  # noqa: E402
from torchrl_elm.config import load_config  # noqa: E402
from torchrl_elm.machine import machine_info  # noqa: E402


# ---------------------------------------------------------------------------------- loop part
def _batch_frames(recipe: str, share: int) -> int:
    """The recipe's ``frames_per_batch`` rounded up to a multiple of ``share``."""
    per_batch = load_config(CONFIGS / f"{recipe}.yaml").frames_per_batch
    return -(-per_batch // share) * share


def loop_cells(recipe: str, frames: int, collectors: list[int], ranks: list[int]) -> list[dict[str, Any]]:
    """One training run per collector count, then per rank count, at the same frames_per_batch."""
    num_envs = load_config(CONFIGS / f"{recipe}.yaml").num_envs
    per_batch = _batch_frames(recipe, num_envs * max(collectors) * max(ranks))
    cells = [("collectors", k, (), (f"collectors={k}",)) for k in collectors]
    cells += [("ranks", n, ("-m", "torch.distributed.run", "--standalone", f"--nproc-per-node={n}"), ())
              for n in ranks]
    rows = []
    for kind, count, launcher, sets in cells:
        row = run_loop(recipe, frames, None, ROOT, launcher=launcher,
                       sets=(f"frames_per_batch={per_batch}", "checkpoint_every=0", *sets))
        row |= {"kind": kind, "count": count, "frames_per_batch": per_batch, "num_envs": num_envs}
        rows.append(row)
        print(f"{recipe} {kind}={count}: {row['fps']:.0f} frames/s", flush=True)
    return rows


def loop_table(rows: list[dict[str, Any]]) -> str:
    lines = ["| recipe | processes | frames | frames/s (all) | frames/s (after warm-up) | warm-up s | collect s | "
             "solve s |", "|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        s = r["seconds"]
        lines.append(f"| {r['recipe']} | {r['kind']}={r['count']} | {r['frames']} | {r['fps']:.0f} | "
                     f"{r.get('loop_fps', float('nan')):.0f} | {s.get('warm_up', 0):.1f} | {s.get('collect', 0):.1f} | "
                     f"{s.get('solve', 0):.1f} |")
    return "\n".join(lines)


# -------------------------------------------------------------------------------- memory part
def _status_mb(field: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024
    return float("nan")


def memory_case(n: int, features: int, storage: str, scratch: str) -> dict[str, Any]:
    """Runs in a subprocess: a replay of ``n`` transitions on ``storage`` filled, then one update."""
    import resource

    from torchrl_elm.config import load_config
    from torchrl_elm.replay_storage import make_storage

    cfg = load_config(buffer_size=n, replay_storage=storage, replay_dir=scratch if storage == "memmap" else None)
    loss, replay, batch, fill = synthetic_replay(n, features, rounds=1, storage=make_storage(cfg))
    tic = time.perf_counter()
    replay.extend(batch(BATCH))
    loss.solve_(replay.contents(), gram_kept=True)
    return {"n": n, "features": features, "storage": storage, "fill_seconds": fill,
            "update_seconds": time.perf_counter() - tic, "feature_mb": 2 * 4 * n * features / 2**20,
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "rss_anon_mb": _status_mb("RssAnon"), "rss_file_mb": _status_mb("RssFile")}


def run_memory(n: int, features: int, storage: str) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as scratch:
        code = (f"import json, sys; sys.path.insert(0, {str(ROOT)!r}); from recipes.bench_scaling import memory_case; "
                f"print(json.dumps(memory_case({n}, {features}, {storage!r}, {scratch!r})))")
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              env={**os.environ, "OMP_NUM_THREADS": "1"})
    if proc.returncode:
        raise RuntimeError(f"memory case N={n} storage={storage} failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def memory_table(rows: list[dict[str, Any]]) -> str:
    lines = ["| N | L | replay_storage | features MB (s, s′) | peak RSS MB | resident anon MB | resident file MB |",
             "|---:|---:|---|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['n']:,} | {r['features']} | {r['storage']} | {r['feature_mb']:.0f} | "
                     f"{r['peak_rss_mb']:.0f} | {r['rss_anon_mb']:.0f} | {r['rss_file_mb']:.0f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--part", choices=("loop", "memory", "all"), default="all")
    parser.add_argument("--recipe", default="maze_elm")
    parser.add_argument("--frames", type=int, default=12_000)
    parser.add_argument("--collectors", type=int, nargs="+", default=[1, 2, 4])
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--replay", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    parser.add_argument("--features", type=int, default=64)
    parser.add_argument("--out", type=Path, default=ROOT / "recipes" / "results" / "bench_scaling.json")
    args = parser.parse_args(argv)

    result: dict[str, Any] = {"machine": machine_info(), "command": " ".join(sys.argv),
                              "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    if args.part in ("loop", "all"):
        result["loop"] = loop_cells(args.recipe, args.frames, args.collectors, args.ranks)
        print(loop_table(result["loop"]))
    if args.part in ("memory", "all"):
        rows = []
        for n in args.replay:
            for storage in ("memory", "memmap"):
                rows.append(run_memory(n, args.features, storage))
                print(f"N={n} {storage}: peak RSS {rows[-1]['peak_rss_mb']:.0f} MB", flush=True)
        result["memory"] = rows
        print(memory_table(rows))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
