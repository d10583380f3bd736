"""The DQN baseline's value network: a :class:`ConvTrunk` for images, then TorchRL's ``MLP``."""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import Tensor, nn
from torchrl.modules import MLP

from torchrl_elm.modules.conv_trunk import ConvTrunk


class QNetwork(nn.Module):
    """Q-values of every action: ``(*batch, *in_shape)`` → ``(*batch, num_actions)``, trained by gradients.

    Image inputs ``(C, H, W)`` go through a :class:`ConvTrunk` (ReLU convs, the part CH-ELM can
    reuse frozen); its flattened maps, or a vector input, through an MLP with ReLU hidden layers.

    Args:
        in_shape: the observation's shape: ``(C, H, W)`` or ``(d,)``.
        num_actions: number of discrete actions.
        channels: conv output channels per layer (images only).
        kernel_sizes: conv kernel sides (images only).
        strides: conv strides (images only).
        hidden: hidden widths of the MLP after the trunk.
        seed: seed of the initial weights (the global RNG is left as it was).

    Examples:
        >>> net = QNetwork(in_shape=(3, 16, 16), num_actions=4, channels=(8,), kernel_sizes=(3,),
        ...                strides=(2,), hidden=(32,))
        >>> net(torch.rand(5, 3, 16, 16)).shape
        torch.Size([5, 4])
        >>> QNetwork(in_shape=(4,), num_actions=2, hidden=(16, 16))(torch.rand(4)).shape
        torch.Size([2])
    """

    def __init__(
        self,
        *,
        in_shape: Sequence[int],
        num_actions: int,
        channels: Sequence[int] = (32, 64),
        kernel_sizes: Sequence[int] = (5, 3),
        strides: Sequence[int] = (2, 2),
        hidden: Sequence[int] = (256,),
        seed: int = 0,
    ) -> None:
        super().__init__()
        in_shape = tuple(int(d) for d in in_shape)
        if len(in_shape) not in (1, 3):
            raise ValueError(f"QNetwork takes (C, H, W) images or (d,) vectors, got in_shape {in_shape}")
        if isinstance(num_actions, bool) or not isinstance(num_actions, int) or num_actions < 1:
            raise ValueError(f"num_actions must be a positive int, got {num_actions!r}")
        hidden = tuple(hidden)
        if any(isinstance(h, bool) or not isinstance(h, int) or h < 1 for h in hidden):
            raise ValueError(f"hidden must be positive ints, got {hidden!r}")
        self.in_shape, self.in_ndim = in_shape, len(in_shape)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            if self.in_ndim == 3:
                self.trunk: ConvTrunk | None = ConvTrunk(in_channels=in_shape[0], channels=channels,
                                                         kernel_sizes=kernel_sizes, strides=strides)
                width = math.prod(self.trunk.output_shape(in_shape))
            else:
                self.trunk, width = None, in_shape[0]
            self.mlp = MLP(in_features=width, out_features=num_actions, num_cells=list(hidden),
                           activation_class=nn.ReLU)

    def forward(self, obs: Tensor) -> Tensor:
        batch = obs.shape[: obs.ndim - self.in_ndim]
        x = obs.reshape(-1, *obs.shape[len(batch):]).float()
        if self.trunk is not None:
            x = self.trunk(x).flatten(1)
        return self.mlp(x).reshape(*batch, -1)
