"""What turns collected batches into a better policy: the closed-form solve or DQN's gradient steps.

The training loop (:mod:`torchrl_elm.train`) is the same for every model; a learner owns the
agent, its replay buffer and its update rule, behind four calls: ``warm_up(batch)`` on the
uniform-random frames, ``store(batch)`` after every collected batch, ``update()`` (the solve, or
the gradient steps) and ``state_dict()`` / ``load_state_dict()`` for checkpoints.

Examples:
    >>> from torchrl_elm.config import load_config
    >>> warmup_frames(load_config(model="helm", init_random_frames=500, encoder_fit_frames=1000))
    1000
    >>> warmup_frames(load_config(model="dqn", init_random_frames=500, encoder_fit_frames=1000))
    500
"""

from __future__ import annotations

from torchrl.envs import EnvBase

from torchrl_elm.config import TrainConfig
from torchrl_elm.learners.closed_form import ClosedFormLearner
from torchrl_elm.learners.gradient import GradientLearner
from torchrl_elm.models import MODELS

Learner = ClosedFormLearner | GradientLearner


def warmup_frames(cfg: TrainConfig) -> int:
    """Random frames before the first update, a multiple of ``num_envs``: enough for the encoder
    fit of an ELM model (``encoder_fit_frames``), ``init_random_frames`` for DQN."""
    frames = cfg.init_random_frames if MODELS[cfg.model].gradient else max(cfg.init_random_frames,
                                                                          cfg.encoder_fit_frames)
    frames = max(frames, 1)
    return -(-frames // cfg.num_envs) * cfg.num_envs


def make_learner(cfg: TrainConfig, env: EnvBase) -> Learner:
    """The learner of ``cfg.model`` for ``env`` (its agent built by :func:`~torchrl_elm.pipeline.make_agent`)."""
    return GradientLearner(cfg, env) if MODELS[cfg.model].gradient else ClosedFormLearner(cfg, env)


__all__ = ["ClosedFormLearner", "GradientLearner", "Learner", "make_learner", "warmup_frames"]
