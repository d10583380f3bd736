"""H-ELM: stacked ELM sparse autoencoders and a random tanh layer (ELM_SPEC section 3.1)."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Sequence

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torch import Tensor

from torchrl_elm.modules.base import FeatureModule, iter_batches
from torchrl_elm.modules.fista import FISTA_VARIANTS, FistaVariant, fista_lasso
from torchrl_elm.modules.random_features import (
    check_positive_float,
    check_positive_int,
    check_seed,
    orthonormalize,
)

_BIAS = 0.1  # the reference code's bias column value
_EPS = 1e-12

FitData = Tensor | TensorDictBase | Iterable[Tensor | TensorDictBase]


def require_reiterable(data: object) -> None:
    """Raises TypeError for one-shot iterators (generators): a layer-wise fit re-reads the data.

    Examples:
        >>> require_reiterable([torch.zeros(2, 3)])
        >>> require_reiterable(iter([torch.zeros(2, 3)]))
        Traceback (most recent call last):
        ...
        TypeError: fit_ reads the data once per layer, so it needs a re-iterable (a Tensor, a TensorDict, a list of batches or a DataLoader), got a one-shot list_iterator
    """
    if isinstance(data, (Tensor, TensorDictBase)):
        return
    try:
        it = iter(data)  # type: ignore[call-overload]
    except TypeError:
        raise TypeError(
            "fit_ expects a Tensor, a TensorDict or a re-iterable of them, "
            f"got {type(data).__name__}"
        ) from None
    if it is data:
        raise TypeError(
            "fit_ reads the data once per layer, so it needs a re-iterable (a Tensor, a "
            "TensorDict, a list of batches or a DataLoader), got a one-shot "
            f"{type(data).__name__}"
        )


def _rowwise_minmax(z: Tensor) -> Tensor:
    """MATLAB ``mapminmax`` on each row (sample) to ``[-1, 1]``."""
    lo = z.amin(dim=1, keepdim=True)
    hi = z.amax(dim=1, keepdim=True)
    return 2.0 * (z - lo) / (hi - lo).clamp_min(_EPS) - 1.0


def _with_bias(x: Tensor) -> Tensor:
    return torch.cat([x, x.new_full((x.shape[0], 1), _BIAS)], dim=1)


def flat_fit_batch(module: FeatureModule, batch: Tensor | TensorDictBase, *, like: Tensor) -> Tensor:
    """Reads one fit batch of ``module`` as a finite ``(N, *in_shape)`` tensor like ``like``.

    Raises:
        ValueError: on a wrong trailing shape or NaN/inf values.
    """
    x = module._input_tensor(batch)
    shape = module.in_shape
    k = len(shape)
    name = type(module).__name__
    if x.ndim < k or tuple(x.shape[x.ndim - k :]) != shape:
        raise ValueError(f"{name} fit data must end with shape {shape}, got {tuple(x.shape)}")
    x = x.reshape(-1, *shape).to(device=like.device, dtype=like.dtype)
    if not torch.isfinite(x).all():
        raise ValueError(f"{name} fit data contains NaN or inf")
    return x


class HELMEncoder(FeatureModule):
    """Hierarchical ELM features, exactly as the authors' reference MATLAB code computes them.

    1. Optional per-sample z-score of the flattened input (MATLAB ``zscore(X')'``, unbiased std).
    2. Per autoencoder layer ``i`` with ``hidden_sizes[i]`` units: ``X~ = [X, 0.1]``,
       ``Z = X~ R_i`` (``R_i`` uniform in ``[-1, 1]``), per-sample min-max of ``Z`` to
       ``[-1, 1]``, then the sparse AE ``min_D 1/2 ||Z D - X~||^2 + l1_penalty ||D||_1`` by
       ``fista_iterations`` of FISTA on ``Z^T Z`` and ``Z^T X~``; the layer output is ``X~ D^T``
       min-max scaled per feature to ``[0, 1]`` with the min/max of the fit data.
    3. Final layer: ``U = [X, 0.1] R_3`` with orthonormal rows (orthonormal columns if
       ``num_features <= hidden_sizes[-1] + 1``), ``l = scale_s / max(U)`` over all fit entries,
       output ``tanh(l U)``.

    Fitting streams sufficient statistics (float64 Gram sums, running min/max) over the data, so
    memory does not grow with the number of samples; it reads the data twice per AE layer and once
    for the final layer, so ``fit_`` needs a re-iterable (a list of batches, a DataLoader).

    FISTA variants: ``"textbook"`` (Beck--Teboulle: step ``1/Lf``, standard momentum) is the
    default because it measured better. On sklearn's digits (70/30 split, ``random_state=0``,
    feature seeds 0..4, float64 ridge read-out on ``G/n`` with a bias column) the default
    700-700-2000 network gave 99.22 +- 0.14 % (textbook) vs 98.78 +- 0.09 % (reference) at
    ridge 1e-8, and the best of the ridge grid 1e-10..1e-6 was 99.26 % vs 98.96 %; with
    200-200-1000, 99.26 +- 0.31 % vs 98.81 +- 0.19 %. ``"reference"`` reproduces the authors'
    MATLAB loop verbatim (step ``2/Lf``, reversed momentum sign: a damped, over-relaxed ISTA on
    the stability boundary of the top eigen-direction) for faithful reproduction.

    Args:
        in_shape: trailing input shape (flattened), e.g. ``(C, H, W)`` or ``d``.
        hidden_sizes: units of each sparse-AE layer (``N1, N2``; may be empty).
        num_features: units of the final random tanh layer (``N3``), the output size.
        scale_s: the ``s`` of ``l = s / max(U)``.
        l1_penalty: the sparse AE's l1 weight ``lambda`` (on unnormalised Gram sums, as in the
            reference code).
        fista_iterations: FISTA iterations per AE layer.
        fista_variant: ``"textbook"`` or ``"reference"`` (see above).
        zscore_input: per-sample z-score of the input first (the reference code's MNIST path).
        seed: seed of the generator drawing ``R_i`` and ``R_3``.
        in_key: input key.
        out_key: output key.

    Examples:
        >>> import torch
        >>> from torchrl_elm.modules.helm import HELMEncoder
        >>> enc = HELMEncoder(in_shape=(1, 8, 8), hidden_sizes=(32, 32), num_features=64, seed=0)
        >>> enc = enc.fit_(torch.rand(100, 1, 8, 8))
        >>> enc.encode(torch.rand(7, 1, 8, 8)).shape
        torch.Size([7, 64])
    """

    def __init__(
        self,
        *,
        in_shape: int | Sequence[int],
        hidden_sizes: Sequence[int] = (700, 700),
        num_features: int = 2000,
        scale_s: float = 0.8,
        l1_penalty: float = 1e-3,
        fista_iterations: int = 50,
        fista_variant: FistaVariant = "textbook",
        zscore_input: bool = True,
        seed: int = 0,
        in_key: NestedKey = "observation",
        out_key: NestedKey = "hidden",
    ) -> None:
        super().__init__(in_shape=in_shape, in_key=in_key, out_key=out_key)
        if isinstance(hidden_sizes, (int, str)) or not isinstance(hidden_sizes, Sequence):
            raise TypeError(f"hidden_sizes must be a sequence of positive ints, got {hidden_sizes!r}")
        self.hidden_sizes = tuple(
            check_positive_int(h, f"hidden_sizes[{i}]") for i, h in enumerate(hidden_sizes)
        )
        self.num_features = check_positive_int(num_features, "num_features")
        self.scale_s = check_positive_float(scale_s, "scale_s")
        self.l1_penalty = check_positive_float(l1_penalty, "l1_penalty", allow_zero=True)
        self.fista_iterations = check_positive_int(fista_iterations, "fista_iterations")
        if fista_variant not in FISTA_VARIANTS:
            raise ValueError(f"unknown fista_variant {fista_variant!r}; expected one of {FISTA_VARIANTS}")
        self.fista_variant = fista_variant
        if not isinstance(zscore_input, bool):
            raise TypeError(f"zscore_input must be a bool, got {type(zscore_input).__name__}")
        d = math.prod(self.in_shape)
        if zscore_input and d < 2:
            raise ValueError(f"zscore_input=True needs at least 2 input values per sample, got {d}")
        self.zscore_input = zscore_input
        check_seed(seed)

        gen = torch.Generator().manual_seed(seed)
        for i, h in enumerate(self.hidden_sizes):
            self.register_buffer(f"ae{i}_random", 2 * torch.rand(d + 1, h, generator=gen) - 1)
            self.register_buffer(f"ae{i}_decoder", torch.zeros(h, d + 1))
            self.register_buffer(f"ae{i}_min", torch.zeros(h))
            self.register_buffer(f"ae{i}_max", torch.ones(h))
            d = h
        r3 = orthonormalize(2 * torch.rand(d + 1, self.num_features, generator=gen) - 1)
        self.register_buffer("final_random", r3)
        self.register_buffer("final_scale", torch.tensor(1.0))
        self.register_buffer("fitted", torch.tensor(False))

    @property
    def out_features(self) -> int:
        """Units of the final tanh layer."""
        return self.num_features

    # ---------------------------------------------------------------- forward pieces
    def _zscore(self, x: Tensor) -> Tensor:
        if not self.zscore_input:
            return x
        mean = x.mean(dim=1, keepdim=True)
        std = x.std(dim=1, keepdim=True)
        return (x - mean) / std.clamp_min(_EPS)

    def _ae_hidden(self, i: int, xb: Tensor) -> Tensor:
        return _rowwise_minmax(xb @ getattr(self, f"ae{i}_random"))

    def _ae_encode(self, i: int, xb: Tensor) -> Tensor:
        return xb @ getattr(self, f"ae{i}_decoder").T

    def _ae_scale(self, i: int, e: Tensor) -> Tensor:
        lo = getattr(self, f"ae{i}_min")
        hi = getattr(self, f"ae{i}_max")
        return (e - lo) / (hi - lo).clamp_min(_EPS)

    def _through(self, x: Tensor, num_layers: int) -> Tensor:
        """Z-score then the first ``num_layers`` fitted AE layers, on a flat ``(N, d)`` input."""
        x = self._zscore(x)
        for i in range(num_layers):
            x = self._ae_scale(i, self._ae_encode(i, _with_bias(x)))
        return x

    def _encode_flat(self, x: Tensor) -> Tensor:
        if not bool(self.fitted):
            raise RuntimeError(f"{type(self).__name__} is not fitted: call fit_(data) first")
        x = x.reshape(x.shape[0], -1).to(self.final_random.dtype)
        x = self._through(x, len(self.hidden_sizes))
        return torch.tanh(self.final_scale * (_with_bias(x) @ self.final_random))

    # ---------------------------------------------------------------- fitting
    def _prepare(self, batch: Tensor | TensorDictBase) -> Tensor:
        return flat_fit_batch(self, batch, like=self.final_random)

    @torch.no_grad()
    def fit_(self, data: FitData) -> HELMEncoder:
        """Fits the autoencoders and the final scale on ``data``, layer by layer; returns self.

        Args:
            data: one batch (a Tensor, or a TensorDict holding ``in_key``) or a re-iterable of
                batches; leading dims are flattened, uint8 is mapped to ``[0, 1]``.

        Raises:
            TypeError: if ``data`` is a one-shot iterator or generator.
            ValueError: if the data is empty, has the wrong trailing shape, or is not finite.
        """
        require_reiterable(data)
        return self.fit_stream_(lambda: (self._prepare(b) for b in iter_batches(data)))

    @torch.no_grad()
    def fit_stream_(self, make_batches: Callable[[], Iterator[Tensor]]) -> HELMEncoder:
        """Fits from a factory of iterators over validated ``(N, *in_shape)`` or ``(N, d)`` tensors.

        Each call of ``make_batches`` must yield the same data; used by :class:`CHELMEncoder` to
        feed trunk outputs.
        """
        self.fitted.fill_(False)
        dtype = self.final_random.dtype
        for i, _ in enumerate(self.hidden_sizes):
            zz = zx = None
            n = 0
            for x in make_batches():
                x = x.reshape(x.shape[0], -1)
                xb = _with_bias(self._through(x, i))
                z = self._ae_hidden(i, xb).double()
                pz, px = z.T @ z, z.T @ xb.double()
                zz, zx = (pz, px) if zz is None else (zz + pz, zx + px)
                n += x.shape[0]
            if n == 0:
                raise ValueError(f"{type(self).__name__}.fit_ got no samples")
            # Sums in float64, the iterations in the weights' dtype (float32: twice as fast, and
            # the decoder agrees with a float64 run to ~1e-7 relative).
            d = fista_lasso(
                zz.to(dtype), zx.to(dtype), l1_penalty=self.l1_penalty, iterations=self.fista_iterations,
                variant=self.fista_variant,
            )
            getattr(self, f"ae{i}_decoder").copy_(d.to(dtype))
            lo = hi = None
            for x in make_batches():
                x = x.reshape(x.shape[0], -1)
                e = self._ae_encode(i, _with_bias(self._through(x, i)))
                blo, bhi = e.amin(0), e.amax(0)
                lo, hi = (blo, bhi) if lo is None else (torch.minimum(lo, blo), torch.maximum(hi, bhi))
            getattr(self, f"ae{i}_min").copy_(lo)
            getattr(self, f"ae{i}_max").copy_(hi)
        umax = None
        n = 0
        for x in make_batches():
            x = x.reshape(x.shape[0], -1)
            u = _with_bias(self._through(x, len(self.hidden_sizes))) @ self.final_random
            m = u.max()
            umax = m if umax is None else torch.maximum(umax, m)
            n += x.shape[0]
        if n == 0:
            raise ValueError(f"{type(self).__name__}.fit_ got no samples")
        if not umax > 0:
            raise ValueError(f"max(U) over the fit data must be positive to set the tanh scale, got {float(umax)}")
        self.final_scale.copy_(self.scale_s / umax)
        self.fitted.fill_(True)
        return self

    def extra_repr(self) -> str:
        return (
            f"in_shape={self.in_shape}, hidden_sizes={self.hidden_sizes}, "
            f"num_features={self.num_features}, fista_variant={self.fista_variant!r}, "
            f"fitted={bool(self.fitted)}"
        )
