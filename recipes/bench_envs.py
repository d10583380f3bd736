"""Benchmark the five environments: steps/second and oracle vs random success rates.

Reads top to bottom: configuration, throughput (random actions, resets included, one core),
success rates (oracle policy vs uniform random policy), then a Markdown table on stdout and
JSON in ``results/bench_envs.json``.

Usage::

    .venv/bin/python recipes/bench_envs.py              # throughput + success, ~1 min
    .venv/bin/python recipes/bench_envs.py --no-oracle  # throughput only
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import gymnasium as gym
import numpy as np
import torch

import envs
from torchrl_elm.machine import machine_info


@dataclass
class Setting:
    """One benchmarked configuration."""

    name: str
    """Row label."""
    env_id: str
    """Registered environment id."""
    kwargs: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments for ``gymnasium.make``."""


THROUGHPUT = [Setting(env_id.split("/")[1], env_id) for env_id in envs.ENV_IDS]
"""Default settings at 64x64 for the steps/second table."""

SUCCESS = THROUGHPUT + [
    Setting(
        "TargetReach hardest (3 links, 36 steps, r=0.05)",
        "torchrl_elm/TargetReach-v0",
        {"links": 3, "joint_steps": 36, "success_radius": 0.05},
    ),
    Setting(
        "Maze 15x15, new maze each episode",
        "torchrl_elm/Maze-v0",
        {"size": 15, "new_maze_each_episode": True, "max_episode_steps": 450},
    ),
    Setting("SlidePuzzle 3x3 depth 40", "torchrl_elm/SlidePuzzle-v0", {"scramble_depth": 40}),
    Setting(
        "SlidePuzzle 4x4 depth 16",
        "torchrl_elm/SlidePuzzle-v0",
        {"rows": 4, "cols": 4, "scramble_depth": 16},
    ),
    Setting(
        "ObjectSorting 6 colours",
        "torchrl_elm/ObjectSorting-v0",
        {"n_classes": 6, "sort_by": "color"},
    ),
    Setting(
        "RockPaperScissors patterned",
        "torchrl_elm/RockPaperScissors-v0",
        {"opponent": "patterned"},
    ),
]
"""Settings for the oracle vs random success table (defaults plus the hardest knobs)."""


def throughput(setting: Setting, seconds: float, seed: int = 0) -> float:
    """Environment steps per second under uniform random actions, resets included."""
    env = gym.make(setting.env_id, **setting.kwargs)
    rng = np.random.default_rng(seed)
    n_actions = env.action_space.n
    env.reset(seed=seed)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for action in rng.integers(n_actions, size=256):
            _, _, terminated, truncated, _ = env.step(int(action))
            if terminated or truncated:
                env.reset()
        steps += 256
    return steps / (time.perf_counter() - start)


def success_rate(setting: Setting, episodes: int, policy: str, seed: int = 0) -> float:
    """Fraction of episodes that end with ``info["is_success"]`` under ``policy``."""
    env = gym.make(setting.env_id, **setting.kwargs)
    rng = np.random.default_rng(seed)
    successes = 0
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        while True:
            if policy == "oracle":
                action = int(rng.choice(env.unwrapped.optimal_actions()))
            else:
                action = int(rng.integers(env.action_space.n))
            _, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                successes += bool(info["is_success"])
                break
    return successes / episodes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.5, help="timing per env")
    parser.add_argument("--episodes", type=int, default=200, help="episodes per policy")
    parser.add_argument("--no-oracle", action="store_true", help="skip the success table")
    parser.add_argument("--out", type=Path, default=Path("results/bench_envs.json"))
    args = parser.parse_args()
    torch.set_num_threads(1)
    cv2.setNumThreads(1)

    results: dict[str, Any] = {
        "machine": machine_info(),
        "image_size": 64,
        "steps_per_second": {},
        "success": {},
    }
    print("| env (64x64, 1 core) | steps/s |\n|---|---:|")
    for setting in THROUGHPUT:
        sps = throughput(setting, args.seconds)
        results["steps_per_second"][setting.name] = sps
        print(f"| {setting.name} | {sps:,.0f} |", flush=True)

    if not args.no_oracle:
        print(f"\n| setting | oracle success | random success |  ({args.episodes} episodes)")
        print("|---|---:|---:|")
        for setting in SUCCESS:
            oracle = success_rate(setting, args.episodes, "oracle")
            random = success_rate(setting, args.episodes, "random")
            results["success"][setting.name] = {"oracle": oracle, "random": random}
            print(f"| {setting.name} | {oracle:.1%} | {random:.1%} |", flush=True)

    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2))
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
