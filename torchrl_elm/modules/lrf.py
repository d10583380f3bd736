"""LRF-ELM: random orthogonal local receptive fields + square-root pooling (ELM_SPEC section 4)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import torch
import torch.nn.functional as F
from tensordict.utils import NestedKey
from torch import Tensor

from torchrl_elm.modules.base import FeatureModule
from torchrl_elm.modules.random_features import check_positive_int, check_seed, orthonormalize

ChannelMode = Literal["sequential", "parallel"]
InputNorm = Literal["none", "zscore"]
_CHANNEL_MODES = ("sequential", "parallel")
_INPUT_NORMS = ("none", "zscore")
_EPS = 1e-12


def check_filter_size(filter_size: object, height: int, width: int) -> int:
    """Returns ``filter_size`` if it is a positive int no larger than the ``height`` x ``width`` input."""
    size = check_positive_int(filter_size, "filter_size")
    if size > min(height, width):
        raise ValueError(
            f"filter_size={filter_size} does not fit the {height}x{width} input; expected <= {min(height, width)}"
        )
    return size


def zscore_per_image(x: Tensor, eps: float) -> Tensor:
    """``(N, C, H, W)`` images, each standardised over all its values (std clamped at ``eps``)."""
    flat = x.reshape(x.shape[0], -1)
    return (x - flat.mean(1).view(-1, 1, 1, 1)) / flat.std(1).clamp_min(eps).view(-1, 1, 1, 1)


class LRFEncoder(FeatureModule):
    """ELM with local receptive fields: orthogonal random filters, valid conv, sqrt pooling.

    Per input channel, ``K`` filters of ``r x r`` are drawn N(0, 1) into ``A`` (``r^2 x K``) and
    orthonormalised by QR (columns when ``r^2 >= K``, else rows). The convolution is "valid" with
    no bias and no activation; the nonlinearity is square-root (L2) pooling
    ``h = sqrt(sum_window c^2 + eps)`` over a ``pool_size`` window with ``pool_stride`` and zero
    padding ``pool_size // 2`` (``avg_pool2d * pool_size^2``, ``count_include_pad=True``); the
    pooled maps are flattened. ``pool_stride=1`` is the paper's setting (one output per conv
    position); a larger stride shrinks the feature count, which keeps the primal least-squares
    head affordable for larger images.

    ``channel_mode="sequential"`` sums the per-channel convolutions into each of the ``K`` maps
    (a normal conv2d); ``"parallel"`` keeps the ``C * K`` channel-map pairs separate.

    ``input_norm="zscore"`` standardises each sample (over all its pixels) first; ``"none"``
    keeps the input as given (uint8 images become ``[0, 1]``). On the sklearn digits benchmark
    z-scoring matched or beat ``"none"`` in every setting tried and made the accuracy much less
    sensitive to the ridge, so it is the default.

    Args:
        in_shape: ``(C, H, W)`` of the input images.
        num_maps: number of random filters ``K`` per input channel.
        filter_size: filter side ``r``.
        pool_size: side of the square pooling window.
        pool_stride: pooling stride.
        channel_mode: ``"sequential"`` or ``"parallel"`` (see above).
        input_norm: ``"none"`` or ``"zscore"``.
        seed: seed of the generator drawing the filters.
        in_key: input key.
        out_key: output key.

    Examples:
        >>> import torch
        >>> from torchrl_elm.modules.lrf import LRFEncoder
        >>> enc = LRFEncoder(in_shape=(3, 16, 16), num_maps=8, filter_size=5, seed=0)
        >>> enc.out_features
        288
        >>> enc.encode(torch.rand(2, 4, 3, 16, 16)).shape
        torch.Size([2, 4, 288])
    """

    def __init__(
        self,
        *,
        in_shape: Sequence[int],
        num_maps: int = 16,
        filter_size: int = 4,
        pool_size: int = 3,
        pool_stride: int = 2,
        channel_mode: ChannelMode = "sequential",
        input_norm: InputNorm = "zscore",
        seed: int = 0,
        in_key: NestedKey = "observation",
        out_key: NestedKey = "hidden",
    ) -> None:
        super().__init__(in_shape=in_shape, in_key=in_key, out_key=out_key, image=True)
        c, h, w = self.in_shape
        self.num_maps = check_positive_int(num_maps, "num_maps")
        self.filter_size = check_filter_size(filter_size, h, w)
        self.pool_size = check_positive_int(pool_size, "pool_size")
        self.pool_stride = check_positive_int(pool_stride, "pool_stride")
        if channel_mode not in _CHANNEL_MODES:
            raise ValueError(f"unknown channel_mode {channel_mode!r}; expected one of {_CHANNEL_MODES}")
        if input_norm not in _INPUT_NORMS:
            raise ValueError(f"unknown input_norm {input_norm!r}; expected one of {_INPUT_NORMS}")
        check_seed(seed)
        self.channel_mode = channel_mode
        self.input_norm = input_norm
        self.padding = self.pool_size // 2
        self.conv_hw = (h - self.filter_size + 1, w - self.filter_size + 1)
        self.pooled_hw = tuple(
            (n + 2 * self.padding - self.pool_size) // self.pool_stride + 1 for n in self.conv_hw
        )
        if self.pool_size > min(self.conv_hw):
            raise ValueError(
                f"pool_size={pool_size} is larger than the {self.conv_hw[0]}x{self.conv_hw[1]} "
                f"conv maps ({h}x{w} input, filter_size={filter_size}); expected <= "
                f"{min(self.conv_hw)}"
            )

        gen = torch.Generator().manual_seed(seed)
        r, k = self.filter_size, self.num_maps
        per_channel = [
            orthonormalize(torch.randn(r * r, k, generator=gen)).T.reshape(k, r, r) for _ in range(c)
        ]
        if channel_mode == "sequential":
            weight = torch.stack(per_channel, dim=1)  # (K, C, r, r)
        else:
            weight = torch.cat(per_channel, dim=0).unsqueeze(1)  # (C*K, 1, r, r), groups=C
        self.register_buffer("weight", weight)

    @property
    def num_output_maps(self) -> int:
        """Pooled maps per sample: ``K`` (sequential) or ``C * K`` (parallel)."""
        return self.num_maps * (self.in_shape[0] if self.channel_mode == "parallel" else 1)

    @property
    def out_features(self) -> int:
        """``maps * pooled_height * pooled_width``."""
        return self.num_output_maps * self.pooled_hw[0] * self.pooled_hw[1]

    def _encode_flat(self, x: Tensor) -> Tensor:
        x = x.to(self.weight.dtype)
        if self.input_norm == "zscore":
            x = zscore_per_image(x, _EPS)
        groups = self.in_shape[0] if self.channel_mode == "parallel" else 1
        if self.in_shape[0] > 1:  # the same values; oneDNN's channels-last kernels are 1.7-3x faster on 3 channels
            x = x.contiguous(memory_format=torch.channels_last)
        c = F.conv2d(x, self.weight, groups=groups)
        p = self.pool_size
        pooled = F.avg_pool2d(
            c * c, p, stride=self.pool_stride, padding=self.padding, count_include_pad=True
        )
        return torch.sqrt(pooled * (p * p) + _EPS).flatten(1)

    def extra_repr(self) -> str:
        return (
            f"in_shape={self.in_shape}, num_maps={self.num_maps}, filter_size={self.filter_size}, "
            f"pool_size={self.pool_size}, pool_stride={self.pool_stride}, "
            f"channel_mode={self.channel_mode!r}, out_features={self.out_features}"
        )
