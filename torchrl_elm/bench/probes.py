"""Probes of a trained agent's checkpoint: decision latency, and Q* error where an oracle exists.

* **Decision latency**: the greedy policy's forward on one transformed observation (batch 1,
  one torch thread), timed over many calls; median and 99th percentile in milliseconds.
* **Q RMSE** and **optimal-action rate**: on a fixed set of states drawn by the env's oracle
  (``env.unwrapped.sample_eval_set``, this project's envs), the RMSE between the agent's
  ``action_value`` and the exact Q* for the run's ``gamma``, and the fraction of states whose
  greedy action is optimal. The oracle's raw frames go through the run's own observation
  transforms (those of ``pipeline.make_env``), so the agent sees what it saw in training. An env
  without an oracle gives None for both.

Only the interface every model's checkpoint offers is used: ``agent_io.load_agent`` gives
``(cfg, agent)`` with ``agent.actor`` writing ``"action_value"``, ``agent.greedy`` and
``agent.obs_key``.

Examples:
    >>> probe_checkpoint("results/bench-maze/runs/maze_helm/s0")  # doctest: +SKIP
    {'latency_ms_median': 0.21, 'latency_ms_p99': 0.35, 'latency_calls': 200, 'q_rmse': 0.04, ...}
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import torch
from tensordict import TensorDict
from torchrl.envs import CatFrames, EnvBase, ObservationTransform

from torchrl_elm.agent_io import load_agent
from torchrl_elm.pipeline import flat_transforms, make_env

LATENCY_CALLS = 200
ORACLE_STATES = 200
ORACLE_SEED = 12345
"""Seed of the oracle's state sampler: the same states for every run of a task."""


def transform_observations(env: EnvBase, raw: np.ndarray, key: str) -> torch.Tensor:
    """The env's observation transforms on a batch of raw observations ``raw`` under ``key``.

    A ``CatFrames`` stack is filled with copies of the one frame, as at an episode's first step.

    Args:
        env: a ``TransformedEnv`` from :func:`torchrl_elm.pipeline.make_env`.
        raw: ``(n, ...)`` observations as the Gymnasium env returns them.
        key: the observation key the agent reads.
    """
    td = TensorDict({key: torch.as_tensor(raw)}, batch_size=[len(raw)])
    for transform in flat_transforms(env.transform):
        if not isinstance(transform, ObservationTransform) or key not in transform.in_keys:
            continue
        if isinstance(transform, CatFrames):
            td[key] = torch.cat([td[key]] * transform.N, dim=transform.dim)
        else:
            td = transform.clone()(td)
    return td[key]


def decision_latency(policy: Any, td: TensorDict, calls: int = LATENCY_CALLS) -> dict[str, float]:
    """Median and p99 milliseconds of ``policy(td)`` on one thread (after 10 warm-up calls).

    Examples:
        >>> from tensordict.nn import TensorDictModule
        >>> policy = TensorDictModule(torch.nn.Linear(4, 2), in_keys=["x"], out_keys=["y"])
        >>> out = decision_latency(policy, TensorDict(x=torch.zeros(4)), calls=20)
        >>> 0 < out["latency_ms_median"] <= out["latency_ms_p99"]
        True
    """
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with torch.inference_mode():
            for _ in range(10):
                policy(td)
            times = np.empty(calls)
            for i in range(calls):
                tic = time.perf_counter()
                policy(td)
                times[i] = time.perf_counter() - tic
    finally:
        torch.set_num_threads(threads)
    return {"latency_ms_median": float(np.median(times) * 1e3),
            "latency_ms_p99": float(np.percentile(times, 99) * 1e3), "latency_calls": calls}


def oracle_scores(agent: Any, env: EnvBase, oracle: Any, gamma: float, *, states: int = ORACLE_STATES,
                  seed: int = ORACLE_SEED) -> dict[str, Any]:
    """Q RMSE against the exact Q* and the optimal-action rate on ``states`` oracle states."""
    data = oracle.sample_eval_set(states, seed=seed, gamma=gamma)
    obs = transform_observations(env, data["observations"], agent.obs_key)
    with torch.inference_mode():
        q = agent.actor(TensorDict({agent.obs_key: obs}, batch_size=[len(obs)]))["action_value"]
    q = q.double().cpu()
    q_star = torch.as_tensor(data["q_star"])
    mask = torch.as_tensor(data["optimal_action_mask"])
    greedy = q.argmax(-1)
    return {"q_rmse": float((q - q_star).pow(2).mean().sqrt()),
            "optimal_action_rate": float(mask[torch.arange(len(mask)), greedy].double().mean()),
            "oracle_states": states, "oracle_seed": seed}


def probe_checkpoint(run_dir: str | Path, *, calls: int = LATENCY_CALLS, states: int = ORACLE_STATES) -> dict[str, Any]:
    """Latency and (where the env has an oracle) Q* scores of the run folder's checkpoint.

    Returns:
        ``latency_ms_median``, ``latency_ms_p99``, ``latency_calls``, ``q_rmse``,
        ``optimal_action_rate``, ``oracle_states``, ``oracle_seed`` (the last four None
        without an oracle).

    Raises:
        FileNotFoundError, CheckpointError: as :func:`torchrl_elm.agent_io.load_agent`.
    """
    cfg, agent = load_agent(run_dir)
    env = make_env(cfg, seed=cfg.seed)
    try:
        td = env.reset().select(agent.obs_key)
        out: dict[str, Any] = decision_latency(agent.greedy, td, calls)
        oracle = gymnasium.make(cfg.env, **cfg.env_kwargs_for(evaluation=True)).unwrapped  # the scored task
        try:
            if hasattr(oracle, "sample_eval_set") and not cfg.from_pixels:
                out |= oracle_scores(agent, env, oracle, cfg.gamma, states=states)
            else:
                out |= {"q_rmse": None, "optimal_action_rate": None, "oracle_states": None, "oracle_seed": None}
        finally:
            oracle.close()
    finally:
        env.close()
    return out
