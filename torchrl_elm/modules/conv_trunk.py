"""A small conv stack for CH-ELM, its supervised pre-training and save/load helpers."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from torchrl_elm.modules.base import as_float_input, normalize_shape
from torchrl_elm.modules.random_features import check_positive_float, check_positive_int


class ConvTrunk(nn.Module):
    """Conv + ReLU layers (Nature-DQN by default) mapping ``(*batch, C, H, W)`` to feature maps.

    Leading batch dims are flattened and restored, so an unbatched ``(C, H, W)`` works; uint8 is
    mapped to ``[0, 1]``. The output is ``(*batch, C_out, H_out, W_out)`` (not flattened).

    Args:
        in_channels: input channels ``C``.
        channels: output channels of each conv layer.
        kernel_sizes: kernel side of each conv layer.
        strides: stride of each conv layer.

    Examples:
        >>> import torch
        >>> from torchrl_elm.modules.conv_trunk import ConvTrunk
        >>> trunk = ConvTrunk(in_channels=1, channels=(8, 16), kernel_sizes=(3, 3), strides=(1, 1))
        >>> trunk.output_shape((1, 8, 8))
        (16, 4, 4)
        >>> trunk(torch.rand(1, 8, 8)).shape
        torch.Size([16, 4, 4])
    """

    def __init__(
        self,
        *,
        in_channels: int,
        channels: Sequence[int] = (32, 64, 64),
        kernel_sizes: Sequence[int] = (8, 4, 3),
        strides: Sequence[int] = (4, 2, 1),
    ) -> None:
        super().__init__()
        check_positive_int(in_channels, "in_channels")
        channels, kernel_sizes, strides = tuple(channels), tuple(kernel_sizes), tuple(strides)
        if not (len(channels) == len(kernel_sizes) == len(strides)) or not channels:
            raise ValueError(
                "channels, kernel_sizes and strides must be non-empty and of equal length, got "
                f"{channels}, {kernel_sizes}, {strides}"
            )
        for name, seq in (("channels", channels), ("kernel_sizes", kernel_sizes), ("strides", strides)):
            for i, v in enumerate(seq):
                check_positive_int(v, f"{name}[{i}]")
        self.config: dict[str, Any] = {
            "in_channels": in_channels,
            "channels": list(channels),
            "kernel_sizes": list(kernel_sizes),
            "strides": list(strides),
        }
        layers: list[nn.Module] = []
        c = in_channels
        for out, k, s in zip(channels, kernel_sizes, strides, strict=True):
            layers += [nn.Conv2d(c, out, k, stride=s), nn.ReLU()]
            c = out
        self.layers = nn.Sequential(*layers)

    def output_shape(self, in_shape: Sequence[int]) -> tuple[int, int, int]:
        """``(C_out, H_out, W_out)`` for a ``(C, H, W)`` input; ValueError if it would be empty."""
        c, h, w = normalize_shape(in_shape)
        for layer in self.layers:
            if isinstance(layer, nn.Conv2d):
                k, s = layer.kernel_size[0], layer.stride[0]
                if h < k or w < k:
                    raise ValueError(
                        f"ConvTrunk kernel {k} does not fit the {h}x{w} maps of input {tuple(in_shape)}; "
                        "use smaller kernel_sizes/strides"
                    )
                h, w, c = (h - k) // s + 1, (w - k) // s + 1, layer.out_channels
        return c, h, w

    def forward(self, x: Tensor) -> Tensor:
        x = as_float_input(x, name="ConvTrunk input")
        batch = x.shape[:-3]
        y = self.layers(x.reshape(math.prod(batch), *x.shape[-3:]))
        return y.reshape(*batch, *y.shape[1:])

    def save(self, path: str | os.PathLike) -> None:
        """Saves ``{"config": ..., "state_dict": ...}``; load with :meth:`load`."""
        torch.save({"config": self.config, "state_dict": self.state_dict()}, os.fspath(path))

    @classmethod
    def load(cls, path: str | os.PathLike, **overrides: Any) -> ConvTrunk:
        """Builds a trunk from a file written by :meth:`save` or from a plain state_dict file.

        For a plain state_dict, pass the constructor arguments as ``overrides`` (at least
        ``in_channels``); they also override a saved config.

        Raises:
            FileNotFoundError: if ``path`` does not exist.
            ValueError: if the file is not a torch.save file of a state_dict, or its keys or
                shapes do not match the architecture.
        """
        path = os.fspath(path)
        if not os.path.isfile(path):
            raise FileNotFoundError(f"no ConvTrunk weights file at {path!r}")
        try:
            blob = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as err:  # torch.load of arbitrary bytes raises anything (UnpicklingError, KeyError, ...)
            raise ValueError(f"{path!r} is not a ConvTrunk weights file (not a readable torch.save file of "
                             f"tensors: {type(err).__name__})") from None
        if not isinstance(blob, dict):
            raise ValueError(f"{path!r} is not a ConvTrunk weights file (it holds a {type(blob).__name__}, "
                             "not a state_dict)")
        if "state_dict" in blob and "config" in blob:
            config, state = {**blob["config"], **overrides}, blob["state_dict"]
        else:
            config, state = dict(overrides), blob
        if "in_channels" not in config:
            raise ValueError(f"{path!r} holds a plain state_dict: pass in_channels (and the architecture)")
        trunk = cls(**config)
        try:
            trunk.load_state_dict(state)
        except RuntimeError as err:
            raise ValueError(
                f"weights in {path!r} do not match ConvTrunk({config}): {err}"
            ) from None
        return trunk


def pretrain_conv_trunk(
    images: Tensor,
    labels: Tensor,
    *,
    trunk: ConvTrunk | None = None,
    trunk_kwargs: dict[str, Any] | None = None,
    epochs: int = 10,
    lr: float = 1e-3,
    batch_size: int = 64,
    seed: int = 0,
) -> ConvTrunk:
    """Trains a ConvTrunk + linear head with Adam and cross-entropy; returns the trunk (eval mode).

    Supervised pre-training for CH-ELM, e.g. on digits or on env observations labelled by an
    oracle's action. Initialisation and shuffling are seeded by ``seed`` without touching the
    global RNG.

    Args:
        images: ``(N, C, H, W)`` float or uint8 images.
        labels: ``(N,)`` integer class labels.
        trunk: a trunk to train in place; built from ``trunk_kwargs`` if None.
        trunk_kwargs: ConvTrunk arguments besides ``in_channels`` (taken from ``images``).
        epochs: passes over the data.
        lr: Adam learning rate.
        batch_size: minibatch size.
        seed: seed of the initialisation and the shuffling.

    Examples:
        >>> import torch
        >>> from torchrl_elm.modules.conv_trunk import pretrain_conv_trunk
        >>> x, y = torch.rand(32, 1, 8, 8), torch.arange(32) % 2
        >>> kw = dict(channels=(4,), kernel_sizes=(3,), strides=(1,))
        >>> pretrain_conv_trunk(x, y, trunk_kwargs=kw, epochs=1).output_shape((1, 8, 8))
        (4, 6, 6)
    """
    images = as_float_input(images, name="images")
    if images.ndim != 4:
        raise ValueError(f"images must be (N, C, H, W), got shape {tuple(images.shape)}")
    if not isinstance(labels, Tensor) or labels.dtype.is_floating_point or labels.ndim != 1:
        raise TypeError("labels must be a 1-D integer tensor")
    if labels.shape[0] != images.shape[0]:
        raise ValueError(f"{images.shape[0]} images but {labels.shape[0]} labels")
    check_positive_int(epochs, "epochs")
    check_positive_int(batch_size, "batch_size")
    check_positive_float(lr, "lr")
    labels = labels.long()
    num_classes = int(labels.max()) + 1
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        if trunk is None:
            trunk = ConvTrunk(in_channels=images.shape[1], **(trunk_kwargs or {}))
        feat = math.prod(trunk.output_shape(images.shape[1:]))
        head = nn.Linear(feat, num_classes)
    gen = torch.Generator().manual_seed(seed)
    opt = torch.optim.Adam([*trunk.parameters(), *head.parameters()], lr=lr)
    trunk.train()
    for _ in range(epochs):
        perm = torch.randperm(images.shape[0], generator=gen)
        for idx in perm.split(batch_size):
            loss = F.cross_entropy(head(trunk(images[idx]).flatten(1)), labels[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
    return trunk.eval()
