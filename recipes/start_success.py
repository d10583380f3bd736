"""A run's held-out success over its env's whole start distribution, not over 20 or 100 episodes.

For the shortest-path tasks (maze, puzzle, reach: deterministic steps, ``get_state`` /
``set_state``), whose episodes may start from a small set of states (the puzzle scored at depth
10: 342 boards), a few held-out episodes decide a pass by chance. This script draws ``--resets`` starts
of the env the run is scored on (``reset(seed)`` then ``get_state()``), rolls the run's greedy
policy (``Agent.load``) out once from every distinct start (the envs and the policy are
deterministic, so once is exact), and weighs each start's outcome by how often it was drawn: the
expected held-out success, up to the sampling of the weights. From it follows how likely the
run's own final evaluation (``eval_episodes`` fresh starts, each a success with that
probability) is to reach its threshold: ``gate_pass_probability``, which says whether a pass or
a fail at the 20-episode gate was the policy or the draw.

Usage::

    .venv/bin/python recipes/start_success.py runs/puzzle --resets 20000 --out start_success.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's recipes/ and torchrl_elm when run as a script

import envs  # noqa: E402, F401  (registers the project's env ids)
from recipes.greedy_failures import scored_shortest_path_env  # noqa: E402
from torchrl_elm.agent import Agent  # noqa: E402
from torchrl_elm.atomic_files import write_text_atomic  # noqa: E402
from torchrl_elm.training_loop import resolved_threshold  # noqa: E402


def start_distribution(env: gymnasium.Env, resets: int) -> Counter:
    """How often each start state comes up in ``resets`` resets (seeds ``0..resets-1``)."""
    starts: Counter = Counter()
    for seed in range(resets):
        env.reset(seed=seed)
        starts[env.unwrapped.get_state()] += 1
    return starts


def greedy_outcomes(agent: Agent, env: gymnasium.Env, starts: list[Any]) -> np.ndarray:
    """Whether the greedy policy succeeds from each start, all starts stepped together (one batch)."""
    task = env.unwrapped
    states, success = list(starts), np.zeros(len(starts), bool)
    live = np.arange(len(starts))
    for _ in range(env.spec.max_episode_steps or 10_000):
        if not len(live):
            break
        actions = agent.predict(np.stack([task.set_state(states[i]) for i in live]))[0]
        ended = []
        for i, action in zip(live, actions, strict=True):
            task.set_state(states[i])
            _, _, terminated, _, info = task.step(int(action))
            states[i] = task.get_state()
            success[i] = bool(info["is_success"])
            ended.append(terminated)
        live = live[~np.array(ended)]
    return success


def gate_pass_probability(expected_success: float, episodes: int, threshold: float) -> float:
    """P(a mean of ``episodes`` independent successes, each with ``expected_success``, is ≥ ``threshold``).

    Example:
        >>> round(gate_pass_probability(0.9, 20, 0.9), 3)  # 18 or more of 20
        0.677
    """
    if not 0.0 <= expected_success <= 1.0:
        raise ValueError(f"expected_success must be in [0, 1], got {expected_success}")
    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    needed = math.ceil(threshold * episodes - 1e-9)
    return sum(math.comb(episodes, k) * expected_success**k * (1 - expected_success) ** (episodes - k)
               for k in range(max(needed, 0), episodes + 1))


def start_success(run: str | Path, resets: int = 20_000) -> dict[str, Any]:
    """Expected greedy success of ``run`` over its scored env's start distribution.

    Example:
        >>> start_success("runs/puzzle")["expected_success"]  # doctest: +SKIP
        0.9557
    """
    if resets < 1:
        raise ValueError(f"resets must be at least 1, got {resets}")
    agent = Agent.load(run)
    env, env_kwargs = scored_shortest_path_env(
        agent, "start_success", ", whose steps are deterministic so that one rollout per start is its outcome")
    counts = start_distribution(env, resets)
    starts = list(counts)
    draws = np.array([counts[s] for s in starts])
    success = greedy_outcomes(agent, env, starts)
    expected = int(draws @ success) / resets  # whole draws: exactly 1.0 when every start succeeds
    report = {"run": str(run), "env": agent.config.env, "env_kwargs": env_kwargs, "resets": resets,
              "start_states": len(starts), "expected_success": round(expected, 4),
              "start_states_failed": int((~success).sum())}
    threshold = resolved_threshold(agent.config)
    if threshold is not None:
        episodes = agent.config.eval_episodes
        report.update(threshold=threshold, eval_episodes=episodes,
                      gate_pass_probability=round(gate_pass_probability(expected, episodes, threshold), 4))
    return report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="a run folder (or its checkpoint.pt)")
    parser.add_argument("--resets", type=int, default=20_000, help="starts drawn to weigh the distinct ones")
    parser.add_argument("--out", help="write the report as JSON here")
    args = parser.parse_args()
    torch.set_num_threads(1)
    report = start_success(args.run, args.resets)
    print(json.dumps(report, indent=2))
    if args.out:
        write_text_atomic(Path(args.out), json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
