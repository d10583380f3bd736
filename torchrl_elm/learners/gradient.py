"""The DQN baseline's learner: TorchRL's DQNLoss, Adam and a target-network updater on a replay of observations."""

from __future__ import annotations

import math
from typing import Any

import torch
from tensordict import TensorDictBase
from torch import nn
from torchrl.data import TensorDictReplayBuffer
from torchrl.envs import EnvBase
from torchrl.objectives import HardUpdate, SoftUpdate

from torchrl_elm.config import TrainConfig
from torchrl_elm.divergence import Diverged
from torchrl_elm.errors import NumericalFailure
from torchrl_elm.learners.saved_agent import SavedAgent
from torchrl_elm.n_step import NStepReturns
from torchrl_elm.pipeline import DQNAgent, byte_image_keys, make_agent
from torchrl_elm.replay_storage import make_storage, pixels_as_bytes


class GradientLearner(SavedAgent):
    """Double (or plain) DQN as TorchRL's examples write it, behind the learner interface.

    After every batch, ``updates_per_batch`` gradient steps: a uniform sample of ``batch_size``
    transitions from the replay, ``DQNLoss``, backward, gradient-norm clip, Adam, then the target
    updater (``HardUpdate`` every ``target_update_interval`` steps, or ``SoftUpdate`` with
    ``target_tau``). The replay holds the transformed observations the network reads, images as
    bytes (:func:`~torchrl_elm.replay_storage.pixels_as_bytes`: a quarter of the memory).

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> from torchrl_elm.pipeline import make_env
        >>> cfg = load_config(env="CartPole-v1", model="dqn", batch_size=8, updates_per_batch=2)
        >>> env = make_env(cfg, seed=0)
        >>> learner = GradientLearner(cfg, env)
        >>> _ = learner.warm_up(env.rollout(50))
        >>> sorted(learner.update())
        ['loss', 'q_mean', 'td_error_rmse']
    """

    update_phase = "gradient_steps"
    """The name of ``update``'s share in ``summary.json``'s ``seconds``."""

    def __init__(self, cfg: TrainConfig, env: EnvBase) -> None:
        self.cfg = cfg
        self.agent: DQNAgent = make_agent(cfg, env)
        loss = self.agent.loss
        self.optimizer = torch.optim.Adam(loss.parameters(), lr=cfg.lr)
        if cfg.target_tau is not None:
            self.target = SoftUpdate(loss, tau=cfg.target_tau)
        else:
            # HardUpdate copies on the step after ``value_network_update_interval`` steps without a copy
            self.target = HardUpdate(loss, value_network_update_interval=cfg.target_update_interval - 1)
        image_keys = byte_image_keys(env)
        self.buffer = TensorDictReplayBuffer(storage=make_storage(cfg), batch_size=cfg.batch_size,
                                             transform=pixels_as_bytes(image_keys) if image_keys else None)
        self.n_step = NStepReturns(gamma=cfg.gamma, n_steps=cfg.n_steps)
        self.steps = 0

    def timed_modules(self) -> dict[str, nn.Module]:
        return {}

    def warm_up(self, batch: TensorDictBase) -> TensorDictBase:
        """Stores the uniform-random frames (there is nothing to fit before the first steps)."""
        return self.store(batch)

    def store(self, batch: TensorDictBase) -> TensorDictBase:
        """Adds ``batch`` (as n-step transitions with ``n_steps`` > 1) to the replay; returns it flat."""
        self.buffer.extend(self.n_step(batch).reshape(-1))
        return batch.reshape(-1)

    def update(self) -> dict[str, float]:
        """``updates_per_batch`` gradient steps; the mean loss, the last sample's TD error and its mean max Q."""
        loss_module, total = self.agent.loss, 0.0
        for _ in range(self.cfg.updates_per_batch):
            sample = self.buffer.sample()
            loss = loss_module(sample)["loss"]
            if not torch.isfinite(loss):
                raise Diverged(f"the DQN loss is {loss.item()} after {self.steps} gradient steps")
            self.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            if self.cfg.max_grad_norm is not None:
                nn.utils.clip_grad_norm_(loss_module.parameters(), self.cfg.max_grad_norm)
            self.optimizer.step()
            self.target.step()
            self.steps += 1
            total += loss.item()
        td_error = sample["td_error"].double()
        with torch.no_grad():
            q_values = self.agent.actor(sample.select(self.agent.obs_key))["action_value"]
        return {"loss": total / self.cfg.updates_per_batch,
                "td_error_rmse": math.sqrt(float(td_error.square().mean())),
                "q_mean": float(q_values.max(-1).values.mean())}

    def failure(self, cause: str, **where: Any) -> NumericalFailure:
        advice = (f"lower lr (now {self.cfg.lr:g}) or clip the gradients (max_grad_norm, now "
                  f"{self.cfg.max_grad_norm})")
        return NumericalFailure(f"numerical failure at {where['frames']} frames: {cause}; {advice}", **where)

    def resume_state(self) -> dict[str, Any]:
        """Adam's moments, the gradient-step count and the hard updater's counter."""
        return {"optimizer": self.optimizer.state_dict(), "steps": self.steps,
                "target_counter": getattr(self.target, "counter", 0)}

    def load_resume_state(self, state: dict[str, Any]) -> None:
        self.optimizer.load_state_dict(state["optimizer"])
        self.steps = int(state["steps"])
        if isinstance(self.target, HardUpdate):
            self.target.counter = int(state["target_counter"])
