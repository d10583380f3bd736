"""The frames of one greedy episode, for a video: image observations, or ``render()`` of the env.

An env observed through pixels is recorded from its observations. A vector-state env (CartPole's
4 numbers) is replayed once more on the same seed with ``from_pixels`` (TorchRL's ``GymEnv``
then adds its ``render()`` frames as ``pixels``) while the policy still reads its own key. An env
that cannot render (no ``rgb_array`` mode, pygame missing) gives no frames and a warning: a
video never fails a run.

Examples:
    >>> from torchrl_elm.config import load_config
    >>> from torchrl_elm.pipeline import make_agent, make_env
    >>> cfg = load_config(env="torchrl_elm/Maze-v0", model="elm", overrides=["env_kwargs.size=5",
    ...                   "image_size=16", "model_kwargs.num_features=8", "standardize=false"])
    >>> agent = make_agent(cfg, make_env(cfg, seed=0))
    >>> frames = record_episode(cfg, agent, seed=7)
    >>> frames[0].shape, frames[0].dtype
    ((16, 16, 3), dtype('uint8'))
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np

from torchrl_elm.config import TrainConfig
from torchrl_elm.evaluation import evaluate
from torchrl_elm.pipeline import DQNAgent, ELMAgent, make_env

log = logging.getLogger(__name__)


def record_episode(cfg: TrainConfig, agent: ELMAgent | DQNAgent, seed: int) -> list[np.ndarray]:
    """``(H, W, 3)`` uint8 frames of the greedy episode on ``seed``; [] when the env cannot render.

    Args:
        cfg: the run's config (the env and its transforms).
        agent: the trained agent (its greedy policy plays).
        seed: the episode's seed.
    """
    env = None
    try:
        env = make_env(cfg, seed=seed, evaluation=True)
        if len(env.observation_spec[agent.obs_key].shape) == 3:  # an image: record what the agent sees
            key = agent.obs_key
        else:
            env.close()
            env = make_env(dataclasses.replace(cfg, from_pixels=True, obs_key=agent.obs_key), seed=seed, evaluation=True)
            key = "pixels"
        return evaluate(agent.greedy, env, seeds=[seed], obs_key=key, record_first=True).frames
    except Exception as err:  # any env that cannot render, for any reason: no video
        log.warning("no video: %s cannot render its episodes (%s: %s)", cfg.env, type(err).__name__,
                    " ".join(str(err).split())[:200])
        return []
    finally:
        if env is not None:
            env.close()
