"""ELM Q-learning's learner: the encoder fitted once on the warm-up frames, β solved after every batch."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import torch
from tensordict import TensorDictBase
from torch import nn
from torchrl.data import TensorDictReplayBuffer
from torchrl.envs import EnvBase

from torchrl_elm.config import TrainConfig
from torchrl_elm.distributed import broadcast_module_, rank0, world_size
from torchrl_elm.divergence import Diverged, numerical_failure
from torchrl_elm.errors import CollectiveFailed, NumericalFailure, one_line
from torchrl_elm.gram_replay import GramTrackedReplay
from torchrl_elm.learners.saved_agent import SavedAgent
from torchrl_elm.n_step import NStepReturns
from torchrl_elm.pipeline import ELMAgent, make_agent
from torchrl_elm.replay_storage import make_storage


class ClosedFormLearner(SavedAgent):
    """The encoder is fitted (no gradients) on the warm-up frames and frozen; ``update`` solves β.

    Each transition is encoded once, as it is stored: the replay holds features instead of
    pixels, and solves never re-run the encoder. Fitted-Q over the whole replay keeps the Gram
    matrix in step with the buffer (:class:`~torchrl_elm.gram_replay.GramTrackedReplay`);
    otherwise the buffer is a plain TorchRL one and every solve reads it (or a sample of it).

    Data-parallel (a process group is initialised): every rank holds its ``1 / world_size`` share
    of ``buffer_size``, the loss sums the ranks' statistics at every solve (so β is the same on
    every rank), and the encoder is fitted on rank 0's warm-up frames and broadcast, the same
    on every rank to the bit.

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> from torchrl_elm.pipeline import make_env
        >>> cfg = load_config(env="CartPole-v1", model="elm", model_kwargs={"num_features": 16})
        >>> env = make_env(cfg, seed=0)
        >>> learner = ClosedFormLearner(cfg, env)
        >>> _ = learner.warm_up(env.rollout(50))
        >>> {"td_error_rmse", "bellman_rounds"} <= set(learner.update())
        True
    """

    update_phase = "solve"
    """The name of ``update``'s share in ``summary.json``'s ``seconds``."""

    def __init__(self, cfg: TrainConfig, env: EnvBase) -> None:
        self.cfg = cfg
        self.agent: ELMAgent = make_agent(cfg, env)
        self.n_step = NStepReturns(gamma=cfg.gamma, n_steps=cfg.n_steps)
        self.tracked = cfg.loss_mode == "fitted_q" and cfg.solve_sample_size is None
        share = dataclasses.replace(cfg, buffer_size=-(-cfg.buffer_size // world_size()))  # this rank's
        if self.tracked:
            self._store = GramTrackedReplay(self.agent.loss, capacity=share.buffer_size, storage=make_storage(share))
        else:
            self._store = TensorDictReplayBuffer(storage=make_storage(share))

    @property
    def buffer(self) -> TensorDictReplayBuffer:
        """The TorchRL buffer holding the transitions (a checkpoint saves and restores it)."""
        return self._store.buffer if self.tracked else self._store

    def timed_modules(self) -> dict[str, nn.Module]:
        """Modules whose forward time is reported apart (``seconds.encode``)."""
        return {"encode": self.agent.encoder}

    def warm_up(self, batch: TensorDictBase) -> TensorDictBase:
        """Fits the encoder on the random frames' observations (rank 0's, when data-parallel), then
        stores them as features."""
        obs = batch[self.agent.obs_key]
        if rank0():
            self.agent.encoder.fit_(obs.reshape(-1, *obs.shape[batch.ndim:]))
        broadcast_module_(self.agent.encoder, "fitted-encoder broadcast")
        return self.store(batch)

    def store(self, batch: TensorDictBase) -> TensorDictBase:
        """Encodes ``batch`` (``(num_envs, T)`` or ``(T,)``) once and adds it, flat, to the replay
        (as n-step transitions with ``n_steps`` > 1); returns the one-step transitions, flat."""
        agent = self.agent
        agent.loss.cache_features_(batch)  # on the one-step batch, where s′ of step t is s of t + 1
        features = batch.exclude(agent.obs_key, ("next", agent.obs_key))
        try:
            self._store.extend(self.n_step(features).reshape(-1))
        except ValueError as err:  # non-finite features: the encoder overflowed on these observations
            raise Diverged(f"the new transitions' features are not usable ({one_line(err)})") from err
        return features.reshape(-1)

    def update(self) -> dict[str, float]:
        """One solve (fitted-Q rounds over the replay); its metrics."""
        try:
            if self.tracked:
                metrics = self.agent.loss.solve_(self._store.contents(), gram_kept=True)
            else:
                n, store = self.cfg.solve_sample_size, self._store
                metrics = self.agent.loss.solve_(store[:] if n is None or n >= len(store) else store.sample(n))
        except CollectiveFailed:
            raise
        except (ValueError, RuntimeError) as err:  # non-finite targets, a failed factorisation
            raise Diverged(f"the solve failed ({one_line(err)})") from err
        values = {k: float(v) for k, v in metrics.items()}
        if not all(math.isfinite(v) for v in values.values()) or not torch.isfinite(self.agent.head.beta).all():
            raise Diverged("the fitted-Q iterations diverged (non-finite Q-values)")
        return values

    def failure(self, cause: str, **where: Any) -> NumericalFailure:
        """The NumericalFailure of a :class:`Diverged` ``cause``, with the conditioning and the settings to change."""
        return numerical_failure(cause, self.agent.head, self.cfg, **where)

    def resume_state(self) -> dict[str, Any]:
        """Nothing besides :meth:`state_dict` and the buffer: the Gram comes with the loss's state."""
        return {}

    def load_resume_state(self, state: dict[str, Any]) -> None:
        pass
