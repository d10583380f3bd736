"""The registry of feature extractors: the one place the CLI, the config and the pipeline read.

Adding an encoder is one :func:`register_model` call: its name becomes a valid ``model`` in
``TrainConfig``, a ``--model`` choice of the CLI, and the pipeline builds it with its defaults.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from torchrl_elm.modules import (
    CHELMEncoder,
    ConvTrunk,
    FeatureModule,
    HELMEncoder,
    KeypointELM,
    LRFEncoder,
    QNetwork,
    RandomFeatures,
    SpatialSoftArgmax,
)

Builder = Callable[..., FeatureModule]
"""``builder(in_shape=..., seed=..., in_key=..., out_key=..., **kwargs)`` → a feature module
(``builder(in_shape=..., num_actions=..., seed=..., **kwargs)`` → a Q-network for a gradient model)."""


@dataclass(frozen=True)
class ModelSpec:
    """A registered feature extractor.

    Attributes:
        name: the ``model`` value that selects it.
        summary: one line for ``--help`` and the docs.
        build: the constructor, called with the common keywords and the merged kwargs.
        defaults: constructor arguments that ``TrainConfig.model_kwargs`` overrides key by key.
        image_only: whether it needs ``(C, H, W)`` observations.
        gradient: a value network trained by gradient descent (the DQN baseline): ``build`` then
            takes ``num_actions`` and returns the Q-network, not a feature module.
        standardize: whether its inputs are standardised per element when ``TrainConfig.standardize``
            is left unset (KP-ELM's are not: it z-scores each image itself, and a per-pixel scale
            would weigh a colour by how rarely an object covers that pixel, moving the keypoints).
    """

    name: str
    summary: str
    build: Builder
    defaults: dict[str, Any] = field(default_factory=dict)
    image_only: bool = False
    gradient: bool = False
    standardize: bool = True


MODELS: dict[str, ModelSpec] = {}
"""Every registered model by name, in registration order."""


def register_model(spec: ModelSpec) -> ModelSpec:
    """Adds ``spec`` to :data:`MODELS` (a name can be registered once).

    Examples:
        >>> sorted(MODELS)
        ['chelm', 'dqn', 'elm', 'helm', 'kpelm', 'lrf']
    """
    if spec.name in MODELS:
        raise ValueError(f"model {spec.name!r} is already registered")
    MODELS[spec.name] = spec
    return spec


def model_names() -> tuple[str, ...]:
    """The registered model names (the CLI's ``--model`` choices)."""
    return tuple(MODELS)


CHELM_TRUNK_DEFAULTS: dict[str, Any] = {"channels": (16, 32), "kernel_sizes": (5, 3), "strides": (2, 2)}
"""The CH-ELM trunk's architecture when ``model_kwargs`` names none (and no weights file)."""


def _build_chelm(*, trunk: Any = None, trunk_kwargs: dict[str, Any] | None = None,
                 keypoints: dict[str, Any] | None = None, **kwargs: Any) -> FeatureModule:
    if keypoints is not None:  # KP-ELM's keypoint layer (its SpatialSoftArgmax arguments) as the trunk
        if trunk is not None or trunk_kwargs is not None:
            raise TypeError(f"chelm takes keypoints or a trunk, not both: got keypoints={keypoints!r}, "
                             f"trunk={trunk!r}, trunk_kwargs={trunk_kwargs!r}")
        if not isinstance(keypoints, dict):
            raise TypeError(f"chelm's keypoints must be a mapping of SpatialSoftArgmax arguments, got {keypoints!r}")
        trunk = SpatialSoftArgmax(in_shape=kwargs["in_shape"], seed=kwargs["seed"], **keypoints)
        return CHELMEncoder(trunk=trunk, **kwargs)
    if trunk is None:  # no weights given: a seeded, frozen random conv trunk
        torch.manual_seed(kwargs["seed"])
        conv = ConvTrunk(in_channels=kwargs["in_shape"][0], **(trunk_kwargs or CHELM_TRUNK_DEFAULTS))
        return CHELMEncoder(trunk=conv, **kwargs)
    if isinstance(trunk, (str, os.PathLike)) and Path(trunk).is_dir():  # a DQN run folder: its trained convs
        from torchrl_elm.dqn_trunk import dqn_trunk

        return CHELMEncoder(trunk=dqn_trunk(trunk, in_shape=kwargs["in_shape"]), **kwargs)
    # A weights file: its own saved architecture, unless the user spelled one out.
    return CHELMEncoder(trunk=trunk, trunk_kwargs=trunk_kwargs, **kwargs)


register_model(ModelSpec("elm", "basic ELM: random projection + activation", RandomFeatures,
                         {"num_features": 1024, "activation": "tanh"}))
register_model(ModelSpec("helm", "H-ELM: stacked ELM sparse autoencoders + a random tanh layer", HELMEncoder,
                         {"hidden_sizes": (512,), "num_features": 1024, "scale_s": 10.0}))
register_model(ModelSpec("lrf", "LRF-ELM: random orthogonal conv filters + square-root pooling", LRFEncoder,
                         {"num_maps": 8, "filter_size": 5, "pool_size": 3, "pool_stride": 4}, image_only=True))
register_model(ModelSpec(
    "kpelm", "KP-ELM: random colour filters' spatial soft-argmax keypoints + a random cosine layer", KeypointELM,
    {"num_maps": 16, "filter_size": 1, "temperature": 1.0, "num_features": 2048, "input_scale": 1.0}, image_only=True,
    standardize=False,
))
register_model(ModelSpec(
    "chelm", "CH-ELM: a frozen CNN trunk (random, pre-trained, a DQN run's, or keypoints) + H-ELM", _build_chelm,
    {"helm": {"hidden_sizes": (512,), "num_features": 1024, "scale_s": 10.0}},
    image_only=True,
))
register_model(ModelSpec(
    "dqn", "the baseline: TorchRL's DQNLoss on a CNN (images) or MLP (vectors), trained by Adam", QNetwork,
    {"channels": (32, 64), "kernel_sizes": (5, 3), "strides": (2, 2), "hidden": (256,)},
    gradient=True,
))
