"""Rebuilds a trained agent from its checkpoint, and evaluates it."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from torchrl_elm.checkpoint import load_checkpoint
from torchrl_elm.config import ConfigError, TrainConfig, load_config
from torchrl_elm.errors import CheckpointError
from torchrl_elm.evaluation import evaluate, final_eval_seeds
from torchrl_elm.learners.saved_agent import load_agent_state
from torchrl_elm.pipeline import DQNAgent, ELMAgent, make_agent, make_env, make_eval_env
from torchrl_elm.recording import record_episode
from torchrl_elm.video import VIDEO_SUFFIXES, write_video


def load_agent(path: str | Path) -> tuple[TrainConfig, ELMAgent | DQNAgent]:
    """The config and agent (encoder buffers, β, target β, statistics, ε) of a checkpoint.

    Raises:
        FileNotFoundError: when there is no checkpoint at ``path``.
        CheckpointError: when it is not a readable torchrl_elm checkpoint, or does not fit the
            agent its own config builds.
    """
    payload = load_checkpoint(path)
    try:
        cfg = TrainConfig(**payload["config"])
    except (ConfigError, TypeError) as err:
        raise CheckpointError(f"{str(path)!r} holds an invalid config: {err}") from err
    env = make_env(cfg, seed=cfg.seed)
    try:
        agent = make_agent(cfg, env)
        load_agent_state(agent, payload)
    except (RuntimeError, KeyError) as err:  # load_state_dict: missing, unexpected or mis-shaped entries
        raise CheckpointError(f"{str(path)!r} does not match the agent its config builds: "
                              f"{' '.join(str(err).split())[:300]}") from err
    finally:
        env.close()
    return cfg, agent


def evaluate_checkpoint(path: str | Path, *, episodes: int | None = None, video: str | None = None,
                        env_kwargs: Sequence[str] = ()) -> dict[str, Any]:
    """Greedy evaluation on the run's final (held-out) seeds: reproduces its summary's figures.

    With ``video``, the first episode is written there (replayed with ``render()`` for a
    vector-state env); an env that cannot render gives ``"video": None`` and a warning.
    ``env_kwargs`` (``KEY=VALUE`` items, values read as YAML) replace entries of the kwargs the
    run's evaluation envs are made with — the agent scored on another setting of its env.

    Examples:
        >>> evaluate_checkpoint("runs/maze", episodes=5)  # doctest: +SKIP
        {'checkpoint': 'runs/maze', 'episodes': 5, 'return_mean': 0.95, ...}
        >>> evaluate_checkpoint("runs/puzzle", episodes=100, env_kwargs=["scramble_depth=8"])  # doctest: +SKIP
        {..., 'env_kwargs': {'scramble_depth': 8}, 'success_rate': 0.99, ...}
    """
    bad = [item for item in env_kwargs if not isinstance(item, str) or "=" not in item or item.startswith("=")]
    if bad:
        raise ConfigError(f"an env kwarg must be KEY=VALUE, got {bad[0]!r}")
    cfg, agent = load_agent(path)
    if env_kwargs:
        cfg = load_config(overrides=[f"eval_env_kwargs.{item}" for item in env_kwargs], **cfg.to_dict())
    return evaluate_agent(cfg, agent, episodes=episodes, video=video, name=str(path))


def evaluate_agent(cfg: TrainConfig, agent: ELMAgent | DQNAgent, *, episodes: int | None = None,
                   video: str | None = None, name: str | None = None) -> dict[str, Any]:
    """:func:`evaluate_checkpoint` of an agent in memory (``name`` is reported as its ``checkpoint``).

    Examples:
        >>> cfg, agent = load_agent("runs/maze")  # doctest: +SKIP
        >>> evaluate_agent(cfg, agent, episodes=5)["episodes"]  # doctest: +SKIP
        5
    """
    if video is not None and Path(video).suffix.lower() not in VIDEO_SUFFIXES:
        raise ValueError(f"video file must end in .gif or .mp4, got {video!r}")
    if episodes is not None and (isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1):
        raise ValueError(f"episodes must be a positive int, got {episodes!r}")
    n = episodes or cfg.eval_episodes
    seeds = final_eval_seeds(cfg.seed, n)
    env = make_eval_env(cfg, seeds)
    try:
        result = evaluate(agent.greedy, env, seeds=seeds, obs_key=agent.obs_key)
    finally:
        env.close()
    out: dict[str, Any] = {"checkpoint": name, "env": cfg.env, "env_kwargs": cfg.env_kwargs_for(evaluation=True),
                           "model": cfg.model, "episodes": n, **result.as_metrics(), "returns": result.returns}
    if video is not None:
        frames = record_episode(cfg, agent, seeds[0])
        out["video"] = str(write_video(video, frames)) if frames else None
    return out
