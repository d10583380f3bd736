"""Rebuilds a trained agent from its checkpoint, and evaluates it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from torchrl_elm.checkpoint import load_checkpoint
from torchrl_elm.config import TrainConfig
from torchrl_elm.evaluation import evaluate, final_eval_seeds
from torchrl_elm.pipeline import Agent, make_agent, make_env, make_eval_env
from torchrl_elm.video import write_video


def load_agent(path: str | Path) -> tuple[TrainConfig, Agent]:
    """The config and agent (encoder buffers, β, target β, statistics, ε) of a checkpoint."""
    payload = load_checkpoint(path)
    cfg = TrainConfig(**payload["config"])
    env = make_env(cfg, seed=cfg.seed)
    agent = make_agent(cfg, env)
    agent.loss.load_state_dict(payload["loss"])
    agent.exploration.load_state_dict(payload["exploration"])
    env.close()
    return cfg, agent


def evaluate_checkpoint(path: str | Path, *, episodes: int | None = None, video: str | None = None) -> dict[str, Any]:
    """Greedy evaluation on the run's final (held-out) seeds: reproduces its summary's figures.

    Examples:
        >>> evaluate_checkpoint("runs/maze", episodes=5)  # doctest: +SKIP
        {'checkpoint': 'runs/maze', 'episodes': 5, 'return_mean': 0.95, ...}
    """
    cfg, agent = load_agent(path)
    n = episodes or cfg.eval_episodes
    seeds = final_eval_seeds(cfg.seed, n)
    env = make_eval_env(cfg, seeds)
    result = evaluate(agent.greedy, env, seeds=seeds, obs_key=agent.obs_key, record_first=video is not None)
    env.close()
    out: dict[str, Any] = {"checkpoint": str(path), "env": cfg.env, "model": cfg.model, "episodes": n,
                           **result.as_metrics(), "returns": result.returns}
    if video is not None:
        out["video"] = str(write_video(video, result.frames))
    return out
