"""What every learner saves of its agent: the loss module's state (weights, targets, statistics) and ε."""

from __future__ import annotations

from typing import Any


class SavedAgent:
    """``state_dict`` / ``load_state_dict`` of ``self.agent``'s loss and exploration modules.

    A checkpoint's ``loss`` entry holds what evaluating the agent needs (the ELM's encoder
    buffers, β, target β and statistics; the DQN's value and target networks), ``exploration``
    the ε-greedy module's state.
    """

    agent: Any

    def state_dict(self) -> dict[str, Any]:
        return {"loss": self.agent.loss.state_dict(), "exploration": self.agent.exploration.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.agent.loss.load_state_dict(state["loss"])
        self.agent.exploration.load_state_dict(state["exploration"])
