"""How does a trained run's greedy policy fail? Where its failed episodes got to, and whether they cycled.

For the shortest-path tasks (maze, puzzle, reach: envs with ``goal_distance()``), steps the saved
run's greedy policy (``Agent.load``) through episodes of the env it is scored on and, for each
episode that does not succeed, records its steps to the goal at the start, the closest it got,
where it ended, and the period of the cycle it ended in (1: an action that changes nothing, 2: a
step back and forth, …; none: its last state was new). Prints one line per failure and a
summary, and with ``--out`` writes them as JSON.

Usage::

    .venv/bin/python recipes/greedy_failures.py recipes/results/recipes/maze_helm/s0 --episodes 60
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import gymnasium
import torch

import envs  # noqa: F401  (registers the project's env ids)
from torchrl_elm.agent import Agent
from torchrl_elm.atomic_files import write_text_atomic

FIRST_SEED = 50_000
"""Episode seeds start here: far from the training and evaluation seeds of the recipes."""


def episode(agent: Agent, env: gymnasium.Env, seed: int) -> dict[str, Any]:
    """One greedy episode: success, steps to the goal (start, closest, end), the cycle it ended in."""
    obs, _ = env.reset(seed=seed)
    task = env.unwrapped
    start = closest = distance = task.goal_distance()
    if start is None:
        raise ValueError(f"{env.spec.id} knows no exact goal distance at {env.spec.kwargs}: greedy_failures needs one")
    last_visit: dict[Any, int] = {}
    period = None
    success = False
    for t in range(env.spec.max_episode_steps or 10_000):
        state = task.get_state()
        period = t - last_visit[state] if state in last_visit else None
        last_visit[state] = t
        obs, _, terminated, truncated, info = env.step(int(agent.predict(obs)[0]))
        distance = task.goal_distance()
        closest = min(closest, distance)
        if terminated or truncated:
            success = bool(info.get("is_success", terminated))
            break
    return {"seed": seed, "success": success, "start_steps": start, "closest_steps": closest,
            "end_steps": distance, "end_cycle_period": period}


def scored_shortest_path_env(agent: Agent, script: str, why: str = "") -> tuple[gymnasium.Env, dict[str, Any]]:
    """The env ``agent``'s run is scored on and its ``gymnasium.make`` kwargs, refusing a task
    without ``goal_distance()`` (naming ``script``, and ``why`` it needs one)."""
    cfg = agent.config
    env_kwargs = cfg.env_kwargs_for(evaluation=True)
    env = gymnasium.make(cfg.env, **env_kwargs)
    if not hasattr(env.unwrapped, "goal_distance"):
        raise ValueError(f"{cfg.env!r} has no goal_distance(): {script} needs a shortest-path task "
                         f"(maze, puzzle, reach){why}")
    return env, env_kwargs


def failures(run: str | Path, episodes: int, first_seed: int = FIRST_SEED) -> dict[str, Any]:
    """The failed episodes of ``run``'s greedy policy among ``episodes`` and a summary of them.

    Example:
        >>> report = failures("runs/maze", episodes=20)  # doctest: +SKIP
        >>> report["summary"]["failed"], report["summary"]["came_within_2_steps"]  # doctest: +SKIP
        (3, 2)
    """
    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    agent = Agent.load(run)
    env, env_kwargs = scored_shortest_path_env(agent, "greedy_failures")
    rows = [episode(agent, env, first_seed + i) for i in range(episodes)]
    failed = [r for r in rows if not r["success"]]
    summary = {
        "episodes": episodes,
        "failed": len(failed),
        "came_within_2_steps": sum(r["closest_steps"] <= 2 for r in failed),
        "ended_stuck": sum(r["end_cycle_period"] == 1 for r in failed),
        "ended_cycling": sum((r["end_cycle_period"] or 0) > 1 for r in failed),
    }
    return {"run": str(run), "env": agent.config.env, "env_kwargs": env_kwargs,
            "summary": summary, "failures": failed}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="a run folder (or its checkpoint.pt)")
    parser.add_argument("--episodes", type=int, default=60)
    parser.add_argument("--first-seed", type=int, default=FIRST_SEED)
    parser.add_argument("--out", help="write the report as JSON here")
    args = parser.parse_args()
    torch.set_num_threads(1)
    report = failures(args.run, args.episodes, args.first_seed)
    for r in report["failures"]:
        print(f"seed {r['seed']}: {r['start_steps']} steps from the goal at the start, closest {r['closest_steps']}, "
              f"ended at {r['end_steps']} in a cycle of period {r['end_cycle_period']}")
    s = report["summary"]
    print(f"{s['failed']} of {s['episodes']} episodes failed: {s['came_within_2_steps']} came within 2 steps of the "
          f"goal; {s['ended_stuck']} ended stuck in one state, {s['ended_cycling']} in a longer cycle")
    if args.out:
        write_text_atomic(Path(args.out), json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
