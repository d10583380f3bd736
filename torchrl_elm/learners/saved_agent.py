"""What a checkpoint holds of an agent: its loss module's state (weights, targets, statistics) and ε.

A checkpoint's ``loss`` entry holds what evaluating the agent needs (the ELM's encoder buffers,
β, target β and statistics; the DQN's value and target networks), ``exploration`` the ε-greedy
module's state. The learners, :func:`torchrl_elm.agent_io.load_agent` and
:meth:`torchrl_elm.Agent.save` all read and write it through the two functions here.

Examples:
    >>> from torchrl_elm.config import load_config
    >>> from torchrl_elm.pipeline import make_agent, make_env
    >>> cfg = load_config(env="CartPole-v1", model="elm", model_kwargs={"num_features": 8})
    >>> parts = make_agent(cfg, make_env(cfg, seed=0))
    >>> sorted(agent_state(parts))
    ['exploration', 'loss']
    >>> load_agent_state(parts, agent_state(parts))
"""

from __future__ import annotations

from typing import Any


def agent_state(parts: Any) -> dict[str, Any]:
    """``{"loss": ..., "exploration": ...}`` of agent ``parts`` (an ``ELMAgent`` or ``DQNAgent``)."""
    return {"loss": parts.loss.state_dict(), "exploration": parts.exploration.state_dict()}


def load_agent_state(parts: Any, state: dict[str, Any]) -> None:
    """Loads what :func:`agent_state` returned (or a checkpoint holding it) into ``parts``."""
    parts.loss.load_state_dict(state["loss"])
    parts.exploration.load_state_dict(state["exploration"])


class SavedAgent:
    """A learner's ``state_dict`` / ``load_state_dict``: :func:`agent_state` of ``self.agent``."""

    agent: Any

    def state_dict(self) -> dict[str, Any]:
        return agent_state(self.agent)

    def load_state_dict(self, state: dict[str, Any]) -> None:
        load_agent_state(self.agent, state)
