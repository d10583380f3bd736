"""torchrl_elm: Extreme Learning Machine Q-learning inside TorchRL pipelines."""

from __future__ import annotations

__version__ = "0.1.0"
"""The package version; the one source (``pyproject.toml`` reads it, ``torchrl-elm --version`` prints it)."""
