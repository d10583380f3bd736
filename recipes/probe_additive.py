"""Is a task's Q* a sum over the objects in its frame? Fit the best such sum to the exact Q* and see.

LRF-ELM reads Q out linearly from pooled responses of local random filters. A pooled feature
sees a few pixels, so away from where objects meet it responds to one object (the arm or the
target, one tile), and the read-out is then a sum of one function per object's own state. This
probe fits the exact ``Q*(s, a)`` with the most general such sum — a free value for every
(object, object state, action), i.e. one-hot features of each object's state — by least squares
on the states ``probe_q_star.py`` samples (one random action per state, the recipe's ridge),
and scores the greedy action on held-out states, beside a uniformly random action's rate. Every
read-out that is a sum over objects, however rich each object's features are, lies in this
class, so its least-squares fit (what a closed-form solve computes) fits Q* no better; a rate
near chance says only features that see two objects at once (a hidden nonlinear layer over the
whole frame, keypoints then a random layer) can order the actions.

The objects:

* ``torchrl_elm/TargetReach-v0``: the arm (its joint configuration) and the target (the
  configuration that places it).
* ``torchrl_elm/SlidePuzzle-v0``: the tile in each cell (cell, tile).

Usage::

    .venv/bin/python recipes/probe_additive.py --config target_reach_any_kpelm --states 20000
    .venv/bin/python recipes/probe_additive.py --config slide_puzzle_depth10_helm --states 20000

Prints one line per training-set size and writes ``<out>/<config stem>.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

import gymnasium
import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's recipes/ and torchrl_elm when run as a script

import envs  # noqa: E402, F401  (registers the project's env ids)
from envs.slide_puzzle import SlidePuzzleEnv  # noqa: E402
from envs.target_reach import TargetReachEnv  # noqa: E402
from recipes.probe_q_star import by_steps_text, optimal_actions_taken, rate_by_steps, results_path  # noqa: E402
from torchrl_elm.atomic_files import write_text_atomic  # noqa: E402
from torchrl_elm.config import load_config  # noqa: E402
from torchrl_elm.machine import machine_info  # noqa: E402
from torchrl_elm.modules import LstsqHead  # noqa: E402
from torchrl_elm.recipes import config_file  # noqa: E402


def reach_objects(env: TargetReachEnv, state) -> list[int]:
    """The arm's configuration (``0 .. n - 1``) and the target's (``n .. 2n - 1``), ``n = joint_steps ** links``."""
    shape = (env.joint_steps,) * env.links
    n = env.joint_steps ** env.links
    return [int(np.ravel_multi_index(state.joints, shape)), n + int(np.ravel_multi_index(state.target, shape))]


def puzzle_objects(env: SlidePuzzleEnv, state) -> list[int]:
    """Each cell's tile, as the index ``cell * cells + tile``."""
    cells = env.rows * env.cols
    return [cell * cells + tile for cell, tile in enumerate(state.tiles)]


OBJECTS: dict[type, tuple[Callable, Callable[[gymnasium.Env], int]]] = {
    TargetReachEnv: (reach_objects, lambda env: 2 * env.joint_steps ** env.links),
    SlidePuzzleEnv: (puzzle_objects, lambda env: (env.rows * env.cols) ** 2),
}
"""Per env class: its state's object indices, and how many (object, state) indices there are."""


def one_hot_objects(env: gymnasium.Env, states: list) -> torch.Tensor:
    """``(len(states), indices)``: 1 at each object's (object, state) index, 0 elsewhere.

    Example:
        >>> import gymnasium, envs
        >>> env = gymnasium.make("torchrl_elm/SlidePuzzle-v0").unwrapped
        >>> one_hot_objects(env, env.evaluation_states(3, seed=0)).sum(1).tolist()  # 9 cells, one tile each
        [9.0, 9.0, 9.0]
    """
    if type(env) not in OBJECTS:
        raise ValueError(f"probe_additive knows the objects of {sorted(c.__name__ for c in OBJECTS)}, "
                         f"got {type(env).__name__}")
    objects, size = OBJECTS[type(env)]
    x = torch.zeros(len(states), size(env))
    for row, state in enumerate(states):
        x[row, objects(env, state)] = 1.0
    return x


def probe(cfg, train_states: int, test_states: int, seed: int) -> dict:
    """The additive fit of ``Q*`` on ``train_states`` (probe_q_star's states) and its held-out scores."""
    env = gymnasium.make(cfg.env, **cfg.env_kwargs_for(evaluation=True)).unwrapped  # the scored task
    train = env.sample_eval_set(train_states, seed=seed, gamma=cfg.gamma)
    test = env.sample_eval_set(test_states, seed=seed + 1, gamma=cfg.gamma)
    x_train, x_test = one_hot_objects(env, train["states"]), one_hot_objects(env, test["states"])
    q_star = torch.as_tensor(train["q_star"])
    action = torch.randint(q_star.shape[1], (train_states,), generator=torch.Generator().manual_seed(seed))
    head = LstsqHead(in_features=x_train.shape[1], out_features=q_star.shape[1], per_output=True,
                     ridge=cfg.ridge)
    head.accumulate(x_train, q_star[torch.arange(train_states), action], action=action).solve_()
    test_correct = optimal_actions_taken(head, x_test, test["optimal_action_mask"])
    return {
        "train_states": train_states,
        "test_states": test_states,
        "features": x_train.shape[1],
        "train_q_rmse": float((head.predict(x_train).double() - q_star).pow(2).mean().sqrt()),
        "train_optimal_action_rate": float(optimal_actions_taken(head, x_train, train["optimal_action_mask"]).mean()),
        "test_optimal_action_rate": float(test_correct.mean()),
        "test_uniform_action_rate": float(torch.as_tensor(test["optimal_action_mask"]).double().mean()),
        "test_optimal_action_rate_by_steps_to_goal": rate_by_steps(test_correct, torch.as_tensor(test["q_star"]),
                                                                   cfg.gamma),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", required=True, help="a recipe name (torchrl-elm recipes) or a YAML file")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config field")
    parser.add_argument("--states", type=int, nargs="+", default=[20000], help="training-set sizes")
    parser.add_argument("--test-states", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="recipes/results/probes/additive")
    args = parser.parse_args()

    cfg = load_config(config_file(args.config), overrides=args.set)
    rows = []
    for n in args.states:
        row = probe(cfg, n, args.test_states, args.seed)
        rows.append(row)
        print(f"{Path(args.config).stem} {args.set or ''} states={n}: sum over objects, {row['features']} "
              f"indices: Q* RMSE {row['train_q_rmse']:.3f}, optimal action {row['train_optimal_action_rate']:.3f} "
              f"(train) {row['test_optimal_action_rate']:.3f} (held out; a uniform action "
              f"{row['test_uniform_action_rate']:.3f}); by steps to the goal: "
              + by_steps_text(row["test_optimal_action_rate_by_steps_to_goal"]), flush=True)
    path = results_path(args.out, args.config, args.set)
    write_text_atomic(path, json.dumps({"config": cfg.to_dict(), "overrides": args.set, "machine": machine_info(),
                                        "rows": rows}, indent=2))
    print(f"results: {path}")


if __name__ == "__main__":
    main()
