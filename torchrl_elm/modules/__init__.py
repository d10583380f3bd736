"""ELM building blocks: frozen feature modules and the closed-form LstsqHead."""

from __future__ import annotations

from torchrl_elm.modules.base import FeatureModule
from torchrl_elm.modules.lstsq_head import LstsqHead

__all__ = ["FeatureModule", "LstsqHead"]
