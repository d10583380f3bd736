"""The optimal and a uniformly random policy's return of MiniGrid envs, for the bare-defaults table.

A one-off record of how recipes/README.md's reference columns were computed (not a shipped tool;
needs ``pip install minigrid``): the optimal return by breadth-first search over the env's
deterministic steps (50 resets, seeds 1000-1049), the random policy's over 200 episodes (seeds
2000-2199).

Usage::

    .venv/bin/python recipes/results/defaults/minigrid/reference_returns.py MiniGrid-DoorKey-5x5-v0
"""

import copy
import sys
from collections import deque

import gymnasium
import minigrid  # noqa: F401  (registers the MiniGrid ids)
import numpy as np


def signature(env):
    """The agent's pose, what it carries and every door's state: a MiniGrid state up to the step count."""
    doors = tuple((i, j, c.is_open, c.is_locked) for i in range(env.grid.width) for j in range(env.grid.height)
                  for c in [env.grid.get(i, j)] if c is not None and c.type == "door")
    return tuple(env.agent_pos), env.agent_dir, None if env.carrying is None else env.carrying.type, doors


def optimal_return(env) -> float:
    """``1 - 0.9 * steps / max_steps`` of the shortest action sequence to the goal from the current state."""
    start = copy.deepcopy(env.unwrapped)
    queue, seen = deque([(start, 0)]), {signature(start)}
    while queue:
        state, depth = queue.popleft()
        for action in range(6):
            nxt = copy.deepcopy(state)
            _, reward, terminated, truncated, _ = nxt.step(action)
            if terminated and reward > 0:
                return 1 - 0.9 * (depth + 1) / start.max_steps
            if not (terminated or truncated) and signature(nxt) not in seen:
                seen.add(signature(nxt))
                queue.append((nxt, depth + 1))
    return 0.0


def main() -> None:
    for name in sys.argv[1:]:
        env = gymnasium.make(name)
        best = []
        for seed in range(1000, 1050):
            env.reset(seed=seed)
            best.append(optimal_return(env))
        rng, random_returns = np.random.default_rng(0), []
        for seed in range(2000, 2200):
            env.reset(seed=seed)
            total, done = 0.0, False
            while not done:
                _, reward, terminated, truncated, _ = env.step(int(rng.integers(env.action_space.n)))
                total, done = total + reward, terminated or truncated
            random_returns.append(total)
        print(f"{name}: optimal return {np.mean(best):.3f}, uniformly random policy {np.mean(random_returns):.3f}")


if __name__ == "__main__":
    main()
