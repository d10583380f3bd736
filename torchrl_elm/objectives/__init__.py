"""TorchRL loss modules with closed-form updates."""

from __future__ import annotations

from torchrl_elm.objectives.lstsq_q import LstsqQLoss

__all__ = ["LstsqQLoss"]
