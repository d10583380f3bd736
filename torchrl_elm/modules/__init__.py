"""ELM building blocks: frozen feature modules, the closed-form LstsqHead and its NormalEquations."""

from __future__ import annotations

from torchrl_elm.modules.base import FeatureModule
from torchrl_elm.modules.chelm import CHELMEncoder
from torchrl_elm.modules.conv_trunk import ConvTrunk, pretrain_conv_trunk
from torchrl_elm.modules.helm import HELMEncoder
from torchrl_elm.modules.keypoints import KeypointELM, SpatialSoftArgmax
from torchrl_elm.modules.lrf import LRFEncoder
from torchrl_elm.modules.lstsq_head import LstsqHead
from torchrl_elm.modules.normal_equations import NormalEquations
from torchrl_elm.modules.q_network import QNetwork
from torchrl_elm.modules.random_features import RandomFeatures
from torchrl_elm.modules.standardize import Standardized

__all__ = [
    "CHELMEncoder",
    "ConvTrunk",
    "FeatureModule",
    "HELMEncoder",
    "KeypointELM",
    "LRFEncoder",
    "LstsqHead",
    "NormalEquations",
    "QNetwork",
    "RandomFeatures",
    "SpatialSoftArgmax",
    "Standardized",
    "pretrain_conv_trunk",
]
