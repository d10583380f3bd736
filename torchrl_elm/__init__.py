"""torchrl_elm: Extreme Learning Machine Q-learning inside TorchRL pipelines.

``torchrl_elm.Agent`` (:class:`torchrl_elm.agent.Agent`) is imported on first use, so that
``import torchrl_elm`` (and ``torchrl-elm --version``) does not import torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from torchrl_elm.agent import Agent

__version__ = "0.1.0"
"""The package version; the one source (``pyproject.toml`` reads it, ``torchrl-elm --version`` prints it)."""

__all__ = ["Agent", "__version__"]


def __getattr__(name: str) -> Any:
    if name == "Agent":
        from torchrl_elm.agent import Agent

        return Agent
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
