"""CH-ELM's trunk taken from a trained DQN run: the thesis's "CNN (DQN) vs H-ELM vs CH-ELM" question.

``model_kwargs.trunk`` naming a run folder of ``torchrl-elm train --model dqn`` gives CH-ELM that
run's trained conv layers, frozen, with a fresh H-ELM fitted on their features. The DQN's
training time is the trunk's pre-training time (``torchrl-elm bench`` adds it to CH-ELM's time
to threshold). The DQN read raw ``[0, 1]`` pixels, so the CH-ELM run sets ``standardize: false``.

Examples:
    >>> trunk = dqn_trunk("runs/maze-dqn", in_shape=(3, 32, 32))  # doctest: +SKIP
    >>> type(trunk).__name__  # doctest: +SKIP
    'ConvTrunk'
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from torchrl_elm.modules import ConvTrunk


def dqn_trunk(run: str | os.PathLike, *, in_shape: Sequence[int]) -> ConvTrunk:
    """The trained :class:`ConvTrunk` of the DQN run in folder ``run``, for ``in_shape`` images.

    Raises:
        FileNotFoundError: when ``run`` holds no checkpoint.
        CheckpointError: when its checkpoint cannot be read.
        ValueError: when the run is not a DQN on images, or observed images of another shape
            (a different ``image_size``, ``grayscale``, ``median_color_distance`` or ``frame_stack``).
    """
    from torchrl_elm.agent_io import load_agent  # the pipeline imports the model registry

    cfg, agent = load_agent(run)
    where = f"model_kwargs.trunk={os.fspath(run)!r}"
    if cfg.model != "dqn":
        raise ValueError(f"{where} is a {cfg.model!r} run; a trunk comes from a 'dqn' run")
    network = agent.network
    if network.trunk is None:
        raise ValueError(f"{where} is a DQN on vector observations {network.in_shape}: it has no conv trunk")
    if tuple(network.in_shape) != tuple(in_shape):
        raise ValueError(f"{where} observed images of shape {network.in_shape}, this run {tuple(in_shape)}: "
                         "use the same image_size, grayscale, median_color_distance and frame_stack")
    return network.trunk
