"""Benchmark: the DQN's replay of images as bytes against float32 — memory per transition, gradient-step time.

The same 2,000 frames (10 envs × 200 steps of the recipe's env at ``--image-size``) fill two
replays: the learner's own (images as ``uint8``, :func:`torchrl_elm.replay_storage.pixels_as_bytes`)
and a plain float32 one; then ``--steps`` gradient steps (sample, ``DQNLoss``, backward, Adam)
on each, alternating, ``--repeats`` times, on one thread.

Usage:
    python recipes/bench_pixel_replay.py --recipe target_reach_any_dqn --image-size 64
    python recipes/bench_pixel_replay.py --recipe maze_dqn --out results/pixel_replay_maze.json
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import torch
from torchrl.data import TensorDictReplayBuffer

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's torchrl_elm when run as a script

from torchrl_elm.config import load_config  # noqa: E402
from torchrl_elm.learners.gradient import GradientLearner  # noqa: E402
from torchrl_elm.machine import machine_info  # noqa: E402
from torchrl_elm.pipeline import make_env  # noqa: E402
from torchrl_elm.recipes import recipe_path  # noqa: E402
from torchrl_elm.replay_storage import make_storage  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recipe", default="target_reach_any_dqn")
    parser.add_argument("--image-size", type=int, default=None, help="the recipe's own when not given")
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=ROOT / "recipes" / "results" / "pixel_replay.json")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    size = {} if args.image_size is None else {"image_size": args.image_size}
    cfg = load_config(recipe_path(args.recipe), updates_per_batch=args.steps, **size)
    env = make_env(cfg, seed=0, num_envs=10)
    learner = GradientLearner(cfg, env)
    batch = env.rollout(200, break_when_any_done=False).reshape(-1)
    env.close()
    replays = {"uint8": learner.buffer,
               "float32": TensorDictReplayBuffer(storage=make_storage(cfg), batch_size=cfg.batch_size)}
    step_ms: dict[str, list[float]] = {name: [] for name in replays}
    for replay in replays.values():
        replay.extend(batch)
    for _ in range(args.repeats):
        for name, replay in replays.items():
            learner.buffer = replay
            start = time.perf_counter()
            learner.update()
            step_ms[name].append((time.perf_counter() - start) / args.steps * 1e3)
    rows = {name: {"bytes_per_transition": replay.storage[: len(replay)].bytes() / len(replay), "gradient_step_ms": step_ms[name],
                   "median_gradient_step_ms": statistics.median(step_ms[name])} for name, replay in replays.items()}
    for name, row in rows.items():
        print(f"{args.recipe} at {cfg.image_size} px, images as {name}: {row['bytes_per_transition'] / 1e3:.1f} kB "
              f"per transition, gradient step {row['median_gradient_step_ms']:.1f} ms (median of "
              f"{', '.join(f'{t:.1f}' for t in row['gradient_step_ms'])})")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"machine": machine_info(), "command": sys.argv, "recipe": args.recipe,
                                    "image_size": cfg.image_size, "steps": args.steps, "rows": rows}, indent=1))
    print(f"results: {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
