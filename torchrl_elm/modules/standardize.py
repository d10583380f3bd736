"""Per-input standardisation in front of any feature module, fitted without gradients."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import torch
from tensordict import TensorDictBase
from torch import Tensor

from torchrl_elm.modules.base import FeatureModule, iter_batches


class _StandardizedBatches:
    """Re-iterable view of fit data, standardised on the fly (the inner fit may re-read it)."""

    def __init__(self, owner: Standardized, data) -> None:
        self._owner, self._data = owner, data

    def __iter__(self) -> Iterator[Tensor]:
        for batch in iter_batches(self._data):
            yield self._owner.standardize(self._owner._input_tensor(batch))


class Standardized(FeatureModule):
    """``encoder((x − mean) / std)`` with the mean and std of every input element fitted by ``fit_``.

    Pixel observations of a fixed scene are dominated by the constant background; removing the
    per-pixel mean leaves what changes (the agent, the target), and CartPole-like states of very
    different scales all reach the random projection at unit scale. ``fit_`` streams float64
    sums over the data once, then fits the wrapped encoder (e.g. the H-ELM autoencoders) on the
    standardised data. It keeps the wrapped encoder's keys and feature count.

    Examples:
        >>> from torchrl_elm.modules import RandomFeatures
        >>> enc = Standardized(RandomFeatures(in_shape=2, num_features=8, seed=0))
        >>> x = torch.randn(100, 2) * torch.tensor([100.0, 0.01])
        >>> enc.fit_(x).encode(x).shape
        torch.Size([100, 8])
    """

    def __init__(self, encoder: FeatureModule, *, min_std: float = 1e-6) -> None:
        if not isinstance(encoder, FeatureModule):
            raise TypeError(f"encoder must be a FeatureModule, got {type(encoder).__name__}")
        super().__init__(in_shape=encoder.in_shape, in_key=encoder.in_keys[0], out_key=encoder.out_keys[0])
        self.encoder = encoder
        self.min_std = float(min_std)
        self.register_buffer("mean", torch.zeros(self.in_shape))
        self.register_buffer("std", torch.ones(self.in_shape))
        self.register_buffer("fitted", torch.tensor(False))

    @property
    def out_features(self) -> int:
        return self.encoder.out_features

    def standardize(self, x: Tensor) -> Tensor:
        """``(x − mean) / std`` on a float ``(N, *in_shape)`` batch."""
        return (x - self.mean.to(x.dtype)) / self.std.to(x.dtype)

    def _encode_flat(self, x: Tensor) -> Tensor:
        if not bool(self.fitted):
            raise RuntimeError("Standardized encoder is not fitted: call fit_ first")
        return self.encoder._encode_flat(self.standardize(x))

    def fit_(self, data: Tensor | TensorDictBase | Iterable[Tensor | TensorDictBase]) -> Standardized:
        """Fits mean/std on ``data`` (one batch or a re-iterable of batches), then the encoder."""
        if not isinstance(data, (Tensor, TensorDictBase)) and iter(data) is data:
            raise TypeError(
                "Standardized.fit_ reads the data twice, so it needs a Tensor, a TensorDict or a "
                f"re-iterable of batches (a list, a DataLoader), got a one-shot {type(data).__name__}"
            )
        total = sq = None
        count = 0
        for batch in iter_batches(data):
            x = self._input_tensor(batch)
            if tuple(x.shape[1:]) != self.in_shape:
                raise ValueError(f"Standardized expected batches of shape (N, {self.in_shape}), got {tuple(x.shape)}")
            x = x.double()
            if not torch.isfinite(x.sum()):
                raise ValueError("Standardized fit data contain NaN or inf")
            total = x.sum(0) if total is None else total + x.sum(0)
            sq = (x * x).sum(0) if sq is None else sq + (x * x).sum(0)
            count += x.shape[0]
        if count < 2:
            raise ValueError(f"Standardized.fit_ needs at least 2 samples, got {count}")
        mean = total / count
        std = (sq / count - mean**2).clamp_min(0).sqrt()
        self.mean.copy_(mean)
        self.std.copy_(torch.where(std > self.min_std, std, torch.ones_like(std)))
        self.fitted.fill_(True)
        self.encoder.fit_(_StandardizedBatches(self, data) if not isinstance(data, (Tensor, TensorDictBase))
                          else self.standardize(self._input_tensor(data)))
        return self
