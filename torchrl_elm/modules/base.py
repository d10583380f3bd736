"""Common base of the frozen ELM feature modules: TensorDict in, TensorDict out."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey
from torch import Tensor

ENCODE_CHUNK_ROWS = 2048
"""Rows encoded at a time: bounds an encoder's intermediate maps (a conv layer's, say) whatever the
batch size, at no cost to batches of a collector's size."""


def as_float_input(x: Tensor, *, name: str = "input") -> Tensor:
    """Returns ``x`` as a float tensor; uint8 images are mapped to ``[0, 1]``.

    Raises:
        TypeError: if ``x`` is not a tensor, or is neither floating point nor uint8.

    Examples:
        >>> as_float_input(torch.tensor([0, 255], dtype=torch.uint8))
        tensor([0., 1.])
    """
    if not isinstance(x, Tensor):
        raise TypeError(f"{name} must be a torch.Tensor, got {type(x).__name__}")
    if x.dtype == torch.uint8:
        return x.float().div_(255.0)
    if not x.is_floating_point():
        raise TypeError(f"{name} must be floating point or uint8, got dtype {x.dtype}")
    return x


class FeatureModule(TensorDictModuleBase):
    """Frozen feature map from ``in_key`` to ``out_key`` accepting any leading batch dims.

    Subclasses pass ``in_shape`` (the trailing input shape, e.g. ``d`` or ``(C, H, W)``) to this
    constructor and implement :meth:`_encode_flat` on a ``(N, *in_shape)`` float tensor returning
    ``(N, out_features)``. Random weights are buffers; nothing is an ``nn.Parameter``.

    Examples:
        >>> from torchrl_elm.modules import RandomFeatures
        >>> from tensordict import TensorDict
        >>> enc = RandomFeatures(in_shape=4, num_features=8, in_key="observation", seed=0)
        >>> enc(TensorDict(observation=torch.zeros(2, 3, 4), batch_size=[2, 3]))["hidden"].shape
        torch.Size([2, 3, 8])
    """

    in_shape: tuple[int, ...]

    def __init__(
        self,
        *,
        in_shape: int | Sequence[int],
        in_key: NestedKey = "observation",
        out_key: NestedKey = "hidden",
        image: bool = False,
    ) -> None:
        """Sets the keys and the validated trailing input shape (``(C, H, W)`` when ``image``)."""
        super().__init__()
        self.in_keys = [in_key]
        self.out_keys = [out_key]
        self.in_shape = normalize_shape(in_shape)
        if image and len(self.in_shape) != 3:
            raise ValueError(f"in_shape must be (C, H, W), got {in_shape!r}")

    @property
    def out_features(self) -> int:
        """Number of features this module writes per sample."""
        raise NotImplementedError

    def _encode_flat(self, x: Tensor) -> Tensor:
        raise NotImplementedError

    def encode(self, x: Tensor) -> Tensor:
        """Maps ``(*batch, *in_shape)`` (float or uint8) to ``(*batch, out_features)``."""
        x = as_float_input(x, name=f"{self.__class__.__name__} input")
        k = len(self.in_shape)
        if tuple(x.shape[x.ndim - k :]) != self.in_shape or x.ndim < k:
            raise ValueError(
                f"{self.__class__.__name__} expected trailing shape {self.in_shape}, "
                f"got input of shape {tuple(x.shape)}"
            )
        batch = x.shape[: x.ndim - k]
        out = self._encode_rows(x.reshape(math.prod(batch), *self.in_shape))
        return out.reshape(*batch, out.shape[-1])

    def _encode_rows(self, flat: Tensor) -> Tensor:
        """:meth:`_encode_flat` on ``(N, *in_shape)``, :data:`ENCODE_CHUNK_ROWS` rows at a time."""
        if flat.shape[0] <= ENCODE_CHUNK_ROWS:
            return self._encode_flat(flat)
        return torch.cat([self._encode_flat(rows) for rows in flat.split(ENCODE_CHUNK_ROWS)])

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict.set(self.out_keys[0], self.encode(tensordict.get(self.in_keys[0])))
        return tensordict

    def fit_(self, data: Tensor | TensorDictBase | Iterable[Tensor | TensorDictBase]) -> FeatureModule:
        """Unsupervised fit without gradients; a no-op for purely random modules. Returns self."""
        return self

    def _input_tensor(self, batch: Tensor | TensorDictBase) -> Tensor:
        """Reads ``in_key`` from a TensorDict (or passes a tensor through) as a float tensor."""
        if isinstance(batch, TensorDictBase):
            batch = batch.get(self.in_keys[0])
        return as_float_input(batch, name=f"{self.__class__.__name__} fit data")


def iter_batches(
    data: Tensor | TensorDictBase | Iterable[Tensor | TensorDictBase],
) -> Iterable[Tensor | TensorDictBase]:
    """Yields ``data`` itself when it is one batch, else each element of the iterable."""
    if isinstance(data, (Tensor, TensorDictBase)):
        yield data
    else:
        yield from data


def normalize_shape(in_shape: int | Sequence[int]) -> tuple[int, ...]:
    """Validates an input shape given as an int or a sequence of positive ints."""
    shape = (in_shape,) if isinstance(in_shape, int) else tuple(in_shape)
    if not shape or not all(isinstance(s, int) and s > 0 for s in shape):
        raise ValueError(f"in_shape must be a positive int or a tuple of positive ints, got {in_shape!r}")
    return shape
