"""Can a recipe's features represent its task's Q*? Fit the exact Q* by least squares and see.

Separates the function approximator from Q-learning: the recipe's encoder (fitted on the sampled
observations, as in training) and a per-action ``LstsqHead`` with the recipe's ridge are fitted to
the env oracle's exact ``Q*(s, a)`` — one random action per sampled state, like one transition
each — and scored on held-out states by the optimal-action rate: how often the argmax of the
fitted Q is an optimal action. If that is low, fitted Q-iteration with the same features and data
cannot do better, whatever its targets. On shortest-path tasks (maze, puzzle, reach) the held-out
rate is also given by the states' distance to the goal (``Q* = γ^d(s′)``), which tells a
representation that blurs the last steps from one that cannot plan far. Where the scored states
are few (the puzzle at depth 10: 342 boards, the maze's start cells), most held-out states were
fitted too; the rate over the held-out states whose frame no fitted state has
(``test_optimal_action_rate_unseen``, with ``test_states_unseen``) is the one that measures
generalisation — fit fewer ``--states`` than there are to see it.

Usage::

    .venv/bin/python recipes/probe_q_star.py --config target_reach_helm
    .venv/bin/python recipes/probe_q_star.py --config target_reach_helm \\
        --set env_kwargs.num_targets=null --states 20000 40000
    .venv/bin/python recipes/probe_q_star.py --config object_sorting_shape_chelm --encoder-states 500
    .venv/bin/python recipes/probe_q_star.py --config target_reach_any_elm --all-actions --episodes 100

``--all-actions`` fits every action's Q* of each state instead of one random action's (as many
targets as states × actions): the features' capacity, apart from how much one transition per state
tells. ``--episodes N`` runs the fitted Q's greedy policy for N episodes of the scored env and
reports their success (``greedy_success_rate``): an optimal-action rate is not a policy's success —
on the arm KP-ELM's fit, 89% optimal actions, succeeded in 35% of 100 episodes, where a trained
run's Q, 86% optimal, succeeded in 85–89% (recipes/README.md, *What the probe measures*).

``--bellman-rounds R`` fits Q not to the exact Q* but by R rounds of fitted Q-iteration over the same
states, each with its sampled action's (or, with ``--all-actions``, every action's) exact transition
from the oracle env, solved by training's ``LstsqQLoss``: targets ``r + γ max_a' Q(s', a')`` from the
previous round's β, the recipe's ridge and γ, plain Q-learning targets (no time limit: for the tasks whose Q* does not depend on the
steps left — maze, puzzle, arm). Every state and action is then covered as no ε-greedy replay
covers them, so a fit that scores as the exact-Q* fit does and a trained run that does not says
the trained run's data, not bootstrapping with these features, is what falls short.

``--encoder-states N`` fits the encoder (H-ELM's autoencoders, the pixel statistics) on only the
first N training states, as a run fits it on its ``encoder_fit_frames`` warm-up frames: a fit that
is good with all states and poor with N says the warm-up, not the features, is short.

Prints one line per training-set size and writes ``results/probes/<config stem>.json``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium
import numpy as np
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictSequential
from torchrl.data import OneHot
from torchrl.modules import QValueActor

import envs  # noqa: F401  (registers the project's env ids)
from envs.oracle import ShortestPathOracle
from torchrl_elm.atomic_files import write_text_atomic
from torchrl_elm.config import load_config
from torchrl_elm.machine import machine_info
from torchrl_elm.modules import LstsqHead
from torchrl_elm.objectives import LstsqQLoss
from torchrl_elm.pipeline import image_transforms, make_encoder
from torchrl_elm.recipes import config_file


def observations(raw, cfg) -> torch.Tensor:
    """The pipeline's image transforms (``image_transforms``: ToTensorImage … GaussianBlur) on uint8 HWC frames."""
    td = TensorDict(pixels=torch.as_tensor(raw), batch_size=[len(raw)])
    for t in image_transforms(cfg, "pixels", tuple(raw.shape[1:])):
        td = t(td)
    return td["pixels"]


def unseen_in(frames, fitted) -> torch.Tensor:
    """Which of ``frames`` are none of the ``fitted`` ones (byte for byte): a held-out draw
    from a small state set (the puzzle scored at depth 10: 342 boards) is mostly a fitted state, and
    only the unseen ones test generalisation."""
    seen = {frame.tobytes() for frame in fitted}
    return torch.tensor([frame.tobytes() not in seen for frame in frames], dtype=torch.bool)


def optimal_actions_taken(head, features, mask) -> torch.Tensor:
    """1.0 where the fitted Q's greedy action on ``features`` is optimal (``mask``), per state."""
    greedy = head.predict(features).argmax(-1)
    return torch.as_tensor(mask)[torch.arange(len(features)), greedy].double()


EPISODE_SEED = 60_000
"""``--episodes`` seeds start here: far from the training and evaluation seeds of the recipes."""


def greedy_success(cfg, encoder, head, episodes: int, seed: int) -> float:
    """Success rate of ``head``'s greedy policy (on ``encoder``'s features) over ``episodes`` episodes of
    the scored env, seeded ``EPISODE_SEED + 1000 * seed`` on: an episode succeeds where its last step
    says ``info["is_success"]``."""
    env = gymnasium.make(cfg.env, **cfg.env_kwargs_for(evaluation=True))
    successes = 0
    for e in range(episodes):
        obs, info = env.reset(seed=EPISODE_SEED + 1000 * seed + e)
        done = False
        while not done:
            action = int(head.predict(encoder.encode(observations(obs[None], cfg)))[0].argmax())
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        successes += bool(info["is_success"])
    env.close()
    return successes / episodes


STEP_BINS = ((1, 1), (2, 2), (3, 4), (5, 8), (9, None))
"""Bins of steps to the goal for the held-out rate of shortest-path tasks."""


def transitions(env, states, actions: torch.Tensor) -> dict[str, torch.Tensor]:
    """The oracle ``env``'s step from each of ``states`` by its action: the next frames (uint8
    HWC), rewards and termination flags (``env`` is the base env: no time limit truncates)."""
    frames, rewards, terminated = [], [], []
    for state, action in zip(states, actions.tolist(), strict=True):
        env.set_state(state)
        frame, reward, term, _, _ = env.step(action)
        frames.append(frame)
        rewards.append(reward)
        terminated.append(term)
    return {"frames": torch.as_tensor(np.stack(frames)), "rewards": torch.tensor(rewards, dtype=torch.float64),
            "terminated": torch.tensor(terminated, dtype=torch.bool)}


ENCODE_CHUNK = 8192
"""Next frames encoded this many at a time: the float images of every action's successor of 20,000
arm states would hold ~5 GB at once."""


def fitted_q_iteration(encoder, head, features, actions, step, next_features, gamma: float, rounds: int) -> None:
    """``rounds`` rounds of fitted Q-iteration on fixed transitions, by training's own
    :class:`~torchrl_elm.objectives.LstsqQLoss` (one-step TD targets, no advantage learning): each
    round solves ``head``'s β for ``r + γ (1 − terminated) max_a' Q(s', a')`` of the round before,
    from the transitions' cached ``features`` and ``next_features`` (``encoder`` is not run again)."""
    actor = QValueActor(TensorDictSequential(encoder, head), spec=OneHot(head.out_features))
    key, terminated = head.in_keys[0], step["terminated"][:, None]
    data = TensorDict({key: features, "action": actions,
                       "next": {key: next_features, "reward": step["rewards"][:, None],
                                "done": terminated, "terminated": terminated}}, batch_size=[len(actions)])
    LstsqQLoss(actor, gamma=gamma, bellman_iterations=rounds).solve_(data)


def rate_by_steps(correct: torch.Tensor, q_star: torch.Tensor, gamma: float) -> dict[str, dict[str, float]]:
    """Optimal-action rate per bin of steps to the goal, from ``Q*(s, a) = gamma ** d(s')``.

    A state ``d`` steps from the goal has ``max_a Q*(s, a) = gamma ** (d - 1)``.

    Example:
        >>> rate_by_steps(torch.tensor([1.0, 0.0, 1.0]), torch.tensor([[1.0, 0.9], [0.9, 0.81], [0.81, 0.9]]), 0.9)
        {'1': {'rate': 1.0, 'states': 1}, '2': {'rate': 0.5, 'states': 2}}
    """
    steps = torch.round(torch.log(q_star.max(-1).values) / torch.log(torch.tensor(gamma, dtype=q_star.dtype))) + 1
    bins = {}
    for low, high in STEP_BINS:
        inside = (steps >= low) & (steps <= (high if high is not None else float("inf")))
        if inside.any():
            name = str(low) if low == high else f"{low}-{high}" if high else f"{low}+"
            bins[name] = {"rate": float(correct[inside].mean()), "states": int(inside.sum())}
    return bins


def by_steps_text(bins: dict[str, dict[str, float]]) -> str:
    """One line of :func:`rate_by_steps`' bins: ``"1: 0.500 (2), 2: 1.000 (1)"``."""
    return ", ".join(f"{name}: {b['rate']:.3f} ({b['states']})" for name, b in bins.items())


def unseen_text(row: dict) -> str:
    """The held-out rate on states the fit never saw, for the printed line."""
    if row["test_optimal_action_rate_unseen"] is None:
        return "every held-out state was fitted"
    return f"{row['test_optimal_action_rate_unseen']:.3f} on the {row['test_states_unseen']} never fitted"


def results_path(out: str | Path, config: str, extras: list[str]) -> Path:
    """``out/<config stem>[_<extras>].json``, ``out`` created; ``=`` and ``/`` (a --set value may hold a
    path) become ``-``.

    Example:
        >>> results_path("/tmp/probes", "maze_helm", ["model_kwargs.num_features=64"]).name
        'maze_helm_model_kwargs.num_features-64.json'
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    file_name = f"{Path(config).stem}{'_' + '_'.join(extras) if extras else ''}.json"
    return out / file_name.replace("=", "-").replace("/", "-")


def probe(cfg, train_states: int, test_states: int, seed: int, encoder_states: int | None = None,
          all_actions: bool = False, episodes: int = 0, bellman_rounds: int = 0) -> dict:
    """The fit of ``Q*`` on ``train_states`` and its held-out scores; the encoder is fitted on the
    first ``encoder_states`` of them (all if None), as training fits it on its warm-up frames.
    ``all_actions`` fits every action's value of each state (else one random action's); ``episodes``
    > 0 adds the fitted Q's greedy success over that many episodes (:func:`greedy_success`);
    ``bellman_rounds`` > 0 fits Q by that many rounds of fitted Q-iteration over the states' exact
    transitions (:func:`fitted_q_iteration`) instead of to Q*."""
    for name, value in (("episodes", episodes), ("bellman_rounds", bellman_rounds)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ValueError(f"{name} must be an int >= 0, got {value!r}")
    if encoder_states is not None and not 1 <= encoder_states <= train_states:
        raise ValueError(f"encoder_states must be between 1 and train_states ({train_states}), got {encoder_states}")
    env = gymnasium.make(cfg.env, **cfg.env_kwargs_for(evaluation=True)).unwrapped  # the scored task
    train = env.sample_eval_set(train_states, seed=seed, gamma=cfg.gamma)
    test = env.sample_eval_set(test_states, seed=seed + 1, gamma=cfg.gamma)
    x_train, x_test = observations(train["observations"], cfg), observations(test["observations"], cfg)
    q_star = torch.as_tensor(train["q_star"])
    action = torch.randint(q_star.shape[1], (train_states,), generator=torch.Generator().manual_seed(seed))

    tic = time.perf_counter()
    x_fit = x_train[:encoder_states]
    encoder = make_encoder(cfg, tuple(x_train.shape[1:]), "pixels").fit_(x_fit)
    features = encoder.encode(x_train)
    head = LstsqHead(in_features=features.shape[-1], out_features=q_star.shape[1], per_output=True, ridge=cfg.ridge)
    if bellman_rounds:
        fitted = torch.arange(train_states)
        if all_actions:  # state i's action a is row a * train_states + i
            fitted, action = fitted.repeat(q_star.shape[1]), torch.arange(q_star.shape[1]).repeat_interleave(train_states)
        step = transitions(env, [train["states"][i] for i in fitted.tolist()], action)
        next_features = torch.cat([encoder.encode(observations(frames.numpy(), cfg))
                                   for frames in step["frames"].split(ENCODE_CHUNK)])
        fitted_q_iteration(encoder, head, features[fitted], action, step, next_features, cfg.gamma, bellman_rounds)
    else:
        if all_actions:
            for a in range(q_star.shape[1]):
                head.accumulate(features, q_star[:, a], action=torch.full((train_states,), a))
        else:
            head.accumulate(features, q_star[torch.arange(train_states), action], action=action)
        head.solve_()
    fit_seconds = time.perf_counter() - tic
    rmse = float((head.predict(features).double() - q_star).pow(2).mean().sqrt())
    test_correct = optimal_actions_taken(head, encoder.encode(x_test), test["optimal_action_mask"])
    unseen = unseen_in(test["observations"], train["observations"])
    by_steps = {}
    if isinstance(env, ShortestPathOracle) and 0 < cfg.gamma < 1:
        by_steps = {"test_optimal_action_rate_by_steps_to_goal":
                    rate_by_steps(test_correct, torch.as_tensor(test["q_star"]), cfg.gamma)}
    return {
        "train_states": train_states,
        "test_states": test_states,
        "encoder_fit_states": len(x_fit),
        "features": features.shape[-1],
        "train_q_rmse": rmse,
        "train_optimal_action_rate": float(optimal_actions_taken(head, features, train["optimal_action_mask"]).mean()),
        "test_optimal_action_rate": float(test_correct.mean()),
        "test_states_unseen": int(unseen.sum()),
        "test_optimal_action_rate_unseen": float(test_correct[unseen].mean()) if unseen.any() else None,
        **by_steps,
        "fitted_actions": "all" if all_actions else "one random per state",
        "targets": f"{bellman_rounds} rounds of fitted Q-iteration" if bellman_rounds else "exact Q*",
        **({"greedy_episodes": episodes, "greedy_success_rate": greedy_success(cfg, encoder, head, episodes, seed)}
           if episodes else {}),
        "fit_seconds": fit_seconds,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", required=True, help="a recipe name (torchrl-elm recipes) or a YAML file")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config field")
    parser.add_argument("--states", type=int, nargs="+", default=[5000, 20000], help="training-set sizes")
    parser.add_argument("--test-states", type=int, default=2000)
    parser.add_argument("--encoder-states", type=int, default=None,
                        help="fit the encoder on only the first N training states (training fits it on "
                             "encoder_fit_frames); default: all of them")
    parser.add_argument("--all-actions", action="store_true",
                        help="fit every action's Q* of each state (default: one random action's, like one transition)")
    parser.add_argument("--episodes", type=int, default=0,
                        help="also run the fitted Q's greedy policy for N episodes of the scored env and report their success")
    parser.add_argument("--bellman-rounds", type=int, default=0,
                        help="fit Q by R rounds of fitted Q-iteration over the states' exact transitions instead of "
                             "to the exact Q* (every state and action covered: bootstrapping alone, without a replay's gaps)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="results/probes")
    args = parser.parse_args()

    cfg = load_config(config_file(args.config), overrides=args.set)
    torch.set_num_threads(cfg.threads or torch.get_num_threads())
    torch.manual_seed(args.seed)
    rows = []
    for n in args.states:
        row = probe(cfg, n, args.test_states, args.seed, args.encoder_states, args.all_actions, args.episodes,
                    args.bellman_rounds)
        rows.append(row)
        print(f"{Path(args.config).stem} {args.set or ''} states={n}: Q* RMSE {row['train_q_rmse']:.3f}, "
              f"optimal action {row['train_optimal_action_rate']:.3f} (train) "
              f"{row['test_optimal_action_rate']:.3f} (held out; {unseen_text(row)}), {row['features']} features "
              f"(encoder fitted on {row['encoder_fit_states']} states), "
              f"fit {row['fit_seconds']:.1f} s to {row['targets']}", flush=True)
        if "greedy_success_rate" in row:
            print(f"  greedy policy of the fit: success {row['greedy_success_rate']:.3f} over {args.episodes} episodes",
                  flush=True)
        if "test_optimal_action_rate_by_steps_to_goal" in row:
            print("  held out by steps to the goal: " + by_steps_text(row["test_optimal_action_rate_by_steps_to_goal"]),
                  flush=True)
    extras = [*args.set, *([f"encoder_states={args.encoder_states}"] if args.encoder_states else []),
              *(["all_actions"] if args.all_actions else []),
              *([f"bellman_rounds={args.bellman_rounds}"] if args.bellman_rounds else [])]
    path = results_path(args.out, args.config, extras)
    write_text_atomic(path, json.dumps({"config": cfg.to_dict(), "overrides": args.set, "machine": machine_info(),
                                       "rows": rows}, indent=2))
    print(f"results: {path}")


if __name__ == "__main__":
    main()
