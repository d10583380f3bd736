"""Random ELM hidden layer: ``h = g(input_scale * x W + b)`` with frozen random ``W``, ``b``."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import torch
from tensordict.utils import NestedKey
from torch import Tensor

from torchrl_elm.modules.base import FeatureModule

Activation = Literal["sigmoid", "tanh", "relu", "cos", "rbf", "linear"]
_ACTIVATIONS = ("sigmoid", "tanh", "relu", "cos", "rbf", "linear")


def check_positive_int(value: object, name: str) -> int:
    """Returns ``value`` if it is a positive int (not a bool), else raises.

    Raises:
        TypeError: if ``value`` is not an int.
        ValueError: if ``value`` is not positive.
    """
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{name} must be a positive int, got {type(value).__name__} {value!r}")
    if value <= 0:
        raise ValueError(f"{name} must be a positive int, got {value}")
    return value


def check_seed(value: object) -> int:
    """Returns ``value`` if it is an int (not a bool): a seed of ``torch.Generator().manual_seed``.

    Raises:
        TypeError: if ``value`` is not an int.
    """
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"seed must be an int, got {type(value).__name__} {value!r}")
    return value


def check_positive_float(value: object, name: str, *, allow_zero: bool = False) -> float:
    """Returns ``float(value)`` if it is a finite positive (or non-negative) real number."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    value = float(value)
    ok = value >= 0 if allow_zero else value > 0
    if not (ok and math.isfinite(value)):
        kind = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be a finite {kind} number, got {value}")
    return value


def orthonormalize(w: Tensor) -> Tensor:
    """Orthonormalises a ``(rows, cols)`` matrix with QR.

    Columns are made orthonormal when ``cols <= rows``, rows otherwise (the ELM-AE / LRF-ELM rule).
    Signs are fixed by the diagonal of ``R`` so the result is a deterministic function of ``w``.

    Examples:
        >>> q = orthonormalize(torch.randn(5, 3, generator=torch.Generator().manual_seed(0)))
        >>> torch.allclose(q.T @ q, torch.eye(3), atol=1e-5)
        True
    """
    transpose = w.shape[1] > w.shape[0]
    a = w.T if transpose else w
    q, r = torch.linalg.qr(a, mode="reduced")
    sign = torch.sign(torch.diagonal(r))
    sign = torch.where(sign == 0, torch.ones_like(sign), sign)
    q = q * sign
    return q.T if transpose else q


class RandomFeatures(FeatureModule):
    """The basic ELM hidden layer on the flattened input, with frozen random weights.

    ``h = g(input_scale * (x @ W) + b)`` where ``x`` is the flattened input (``d`` values),
    ``W ~ N(0, 1) / sqrt(d)`` (the hpelm draw; hpelm's own default multiplies by 3, which here is
    ``input_scale=3``) and ``b ~ N(0, 1) * bias_scale``. With ``orthogonal=True`` ``W`` is
    orthonormalised by QR: orthonormal columns when ``num_features <= d``, else orthonormal rows
    rescaled by ``sqrt(num_features / d)`` so that every column keeps (on average) unit norm, the
    same scale as the Gaussian draw.

    ``activation="rbf"`` gives ``h_j = exp(-gamma * ||x - c_j||^2)`` with centres ``c_j`` drawn
    uniformly from ``center_range`` (the input range; ``[0, 1]`` for images, the uint8 mapping)
    and ``gamma = input_scale / d``; ``bias_scale`` is unused there.

    ``activation="cos"`` gives ``h_j = cos(input_scale * x . w_j + b_j)`` with phases ``b_j``
    uniform in ``[0, 2 pi)``: random Fourier features (Rahimi & Recht 2007) of a Gaussian kernel
    of bandwidth ``sqrt(d) / input_scale``, the sinusoid ELM; ``bias_scale`` is unused there.

    All random tensors are buffers drawn from ``torch.Generator().manual_seed(seed)``: they are
    in ``state_dict``, follow ``.to()``, and ``parameters()`` is empty.

    Args:
        in_shape: trailing input shape, an int ``d`` or e.g. ``(C, H, W)``; flattened.
        num_features: number of hidden units ``L``.
        activation: ``"sigmoid"``, ``"tanh"``, ``"relu"``, ``"cos"``, ``"rbf"`` or ``"linear"``.
        orthogonal: orthonormalise ``W`` (see above).
        input_scale: multiplies ``x @ W`` (for rbf: ``gamma * d``).
        bias_scale: standard deviation of the bias.
        center_range: ``(low, high)`` range the rbf centres are drawn from.
        seed: seed of the generator drawing the weights.
        in_key: input key.
        out_key: output key.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from torchrl_elm.modules.random_features import RandomFeatures
        >>> enc = RandomFeatures(in_shape=(1, 8, 8), num_features=32, seed=0)
        >>> td = TensorDict(observation=torch.rand(5, 1, 8, 8), batch_size=[5])
        >>> enc(td)["hidden"].shape
        torch.Size([5, 32])
        >>> list(enc.parameters())
        []
    """

    def __init__(
        self,
        *,
        in_shape: int | Sequence[int],
        num_features: int,
        activation: Activation = "tanh",
        orthogonal: bool = False,
        input_scale: float = 1.0,
        bias_scale: float = 1.0,
        center_range: tuple[float, float] = (0.0, 1.0),
        seed: int = 0,
        in_key: NestedKey = "observation",
        out_key: NestedKey = "hidden",
    ) -> None:
        super().__init__(in_shape=in_shape, in_key=in_key, out_key=out_key)
        self.num_features = check_positive_int(num_features, "num_features")
        if activation not in _ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}; expected one of {_ACTIVATIONS}")
        if not isinstance(orthogonal, bool):
            raise TypeError(f"orthogonal must be a bool, got {type(orthogonal).__name__}")
        check_seed(seed)
        self.activation = activation
        self.orthogonal = orthogonal
        self.input_scale = check_positive_float(input_scale, "input_scale")
        self.bias_scale = check_positive_float(bias_scale, "bias_scale", allow_zero=True)
        low, high = (float(v) for v in center_range)
        if not high > low:
            raise ValueError(f"center_range must be (low, high) with high > low, got {center_range!r}")
        d = math.prod(self.in_shape)
        gen = torch.Generator().manual_seed(seed)
        if activation == "rbf":
            centers = low + (high - low) * torch.rand(d, self.num_features, generator=gen)
            self.register_buffer("weight", centers)
            self.register_buffer("bias", torch.zeros(self.num_features))
            self.gamma = self.input_scale / d
            return
        w = torch.randn(d, self.num_features, generator=gen)
        if orthogonal:
            w = orthonormalize(w)
            if self.num_features > d:
                w = w * math.sqrt(self.num_features / d)
        else:
            w = w / math.sqrt(d)
        self.register_buffer("weight", w * self.input_scale)
        if activation == "cos":
            bias = torch.rand(self.num_features, generator=gen) * (2 * math.pi)
        else:
            bias = torch.randn(self.num_features, generator=gen) * self.bias_scale
        self.register_buffer("bias", bias)

    @property
    def out_features(self) -> int:
        """Number of hidden units."""
        return self.num_features

    def _encode_flat(self, x: Tensor) -> Tensor:
        x = x.reshape(x.shape[0], -1).to(self.weight.dtype)
        if self.activation == "rbf":
            # ||x - c||^2 = ||x||^2 - 2 x.c + ||c||^2, clamped against round-off.
            d2 = (x * x).sum(1, keepdim=True) - 2 * x @ self.weight + (self.weight**2).sum(0)
            return torch.exp(-self.gamma * d2.clamp_min(0))
        z = torch.addmm(self.bias, x, self.weight)
        if self.activation == "tanh":
            return torch.tanh(z)
        if self.activation == "sigmoid":
            return torch.sigmoid(z)
        if self.activation == "relu":
            return torch.relu(z)
        if self.activation == "cos":
            return torch.cos(z)
        return z

    def extra_repr(self) -> str:
        return (
            f"in_shape={self.in_shape}, num_features={self.num_features}, "
            f"activation={self.activation!r}, orthogonal={self.orthogonal}, "
            f"input_scale={self.input_scale}"
        )
