"""Supervised ELMs (any feature module + LstsqHead) with a scikit-learn-like API.

Used for the thesis's accuracy/RMSE comparisons of the feature extractors.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from typing import Literal

import numpy as np
import torch
from torch import Tensor

from torchrl_elm.modules.base import FeatureModule
from torchrl_elm.modules.lstsq_head import LstsqHead
from torchrl_elm.ridge_selection import DEFAULT_RIDGE_GRID
from torchrl_elm.solvers import SolverName

ArrayLike = Tensor | np.ndarray
Batches = Iterable[tuple[ArrayLike, ArrayLike]]


def _as_tensor(x: ArrayLike, name: str) -> Tensor:
    if isinstance(x, np.ndarray):
        x = torch.from_numpy(x)
    if not isinstance(x, Tensor):
        raise TypeError(f"{name} must be a torch.Tensor or numpy array, got {type(x).__name__}")
    return x


class _Chunks:
    """Re-iterable view of ``(X, y)`` data as batches: in-memory arrays or an iterable of pairs."""

    def __init__(self, x: ArrayLike | Batches, y: ArrayLike | None, batch_size: int) -> None:
        if y is None:
            if isinstance(x, (Tensor, np.ndarray)) or iter(x) is x:
                raise TypeError(
                    "fit(X) without y needs a re-iterable of (X, y) batches (a list or a "
                    "DataLoader, not a one-shot iterator)"
                )
            self._pairs = x
        else:
            x, y = _as_tensor(x, "X"), _as_tensor(y, "y")
            if x.shape[0] != y.shape[0]:
                raise ValueError(f"X and y must have the same number of rows, got {x.shape[0]} and {y.shape[0]}")
            if x.shape[0] == 0:
                raise ValueError("X is empty")
            self._pairs = [(x[i : i + batch_size], y[i : i + batch_size]) for i in range(0, x.shape[0], batch_size)]

    def __iter__(self) -> Iterator[tuple[Tensor, Tensor]]:
        for x, y in self._pairs:
            yield _as_tensor(x, "X"), _as_tensor(y, "y")

    def inputs(self) -> Iterable[Tensor]:
        return _Inputs(self)


class _Inputs:
    def __init__(self, chunks: _Chunks) -> None:
        self._chunks = chunks

    def __iter__(self) -> Iterator[Tensor]:
        return (x for x, _ in self._chunks)


class ELMRegressor:
    """Least-squares regression on frozen ELM features.

    Args:
        encoder: any :class:`~torchrl_elm.modules.FeatureModule`; its ``fit_`` (e.g. the H-ELM
            autoencoders) runs first on the training inputs.
        ridge: λ for :class:`LstsqHead`, or ``"gcv"`` / ``"loo"`` to select it from
            ``ridge_grid`` (LOO streams a second pass over the data).
        solver: the head's solver.
        batch_size: rows per chunk when ``X`` is in memory.

    Examples:
        >>> from torchrl_elm.modules.random_features import RandomFeatures
        >>> x = torch.linspace(-1, 1, 200)[:, None]
        >>> model = ELMRegressor(RandomFeatures(in_shape=1, num_features=50, seed=0), ridge=1e-6)
        >>> model.fit(x, torch.sin(3 * x)).score(x, torch.sin(3 * x)) > 0.99
        True
    """

    def __init__(
        self,
        encoder: FeatureModule,
        *,
        ridge: float | Literal["gcv", "loo"] = 1e-3,
        ridge_grid: Sequence[float] = DEFAULT_RIDGE_GRID,
        solver: SolverName = "cholesky",
        batch_size: int = 4096,
    ) -> None:
        if not isinstance(encoder, FeatureModule):
            raise TypeError(f"encoder must be a torchrl_elm FeatureModule, got {type(encoder).__name__}")
        if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
            raise ValueError(f"batch_size must be a positive int, got {batch_size!r}")
        self.encoder = encoder
        self.ridge = ridge
        self.ridge_grid = tuple(ridge_grid)
        self.solver = solver
        self.batch_size = batch_size
        self.head: LstsqHead | None = None
        LstsqHead._check_ridge("gcv" if ridge == "loo" else ridge)

    def _targets(self, y: Tensor) -> Tensor:
        if not y.is_floating_point():
            raise TypeError(f"regression targets must be floating point, got dtype {y.dtype}")
        return y if y.ndim > 1 else y[:, None]

    def _num_outputs(self, chunks: _Chunks) -> int:
        _, y = next(iter(chunks))
        return self._targets(y).shape[-1]

    def fit(self, X: ArrayLike | Batches, y: ArrayLike | None = None) -> ELMRegressor:  # noqa: N803
        """Fits the encoder (if it learns) and solves the head; ``X`` may be batches of (X, y)."""
        chunks = _Chunks(X, y, self.batch_size)
        self._prepare(chunks)
        self.encoder.fit_(chunks.inputs())
        head = LstsqHead(
            in_features=self.encoder.out_features,
            out_features=self._num_outputs(chunks),
            ridge="gcv" if self.ridge in ("gcv", "loo") else self.ridge,
            ridge_grid=self.ridge_grid,
            solver=self.solver,
        )
        with torch.no_grad():
            for xb, yb in chunks:
                head.accumulate(self.encoder.encode(xb), self._targets(yb))
            if self.ridge == "loo":
                data = ((self.encoder.encode(xb), self._targets(yb)) for xb, yb in chunks)
                head.solve_(ridge=head.select_ridge_(method="loo", data=data))
            else:
                head.solve_()
        self.head = head
        return self

    def _prepare(self, chunks: _Chunks) -> None:
        """Inspects the targets before fitting (their trailing shape is kept by predict)."""
        _, y = next(iter(chunks))
        self._y_ndim = y.ndim

    def decision_function(self, X: ArrayLike) -> Tensor:  # noqa: N803
        """Raw head outputs ``(N, m)``."""
        if self.head is None:
            raise RuntimeError(f"{type(self).__name__} is not fitted: call fit() first")
        x = _as_tensor(X, "X")
        with torch.no_grad():
            return torch.cat([self.head.predict(self.encoder.encode(x[i : i + self.batch_size]))
                              for i in range(0, x.shape[0], self.batch_size)])

    def predict(self, X: ArrayLike) -> Tensor:  # noqa: N803
        """Predictions with the training targets' trailing shape."""
        out = self.decision_function(X)
        return out[:, 0] if self._flat_targets else out

    def score(self, X: ArrayLike, y: ArrayLike) -> float:  # noqa: N803
        """Coefficient of determination R² (uniform average over outputs)."""
        pred = self.decision_function(X).double()
        y = self._targets(_as_tensor(y, "y")).double()
        ss_res = ((y - pred) ** 2).sum(0)
        ss_tot = ((y - y.mean(0)) ** 2).sum(0)
        return float((1 - ss_res / ss_tot).mean())

    @property
    def _flat_targets(self) -> bool:
        return self._y_ndim == 1


class ELMClassifier(ELMRegressor):
    """Classification by least squares on one-hot targets; predicts the argmax class.

    Examples:
        >>> from torchrl_elm.modules.random_features import RandomFeatures
        >>> x = torch.randn(300, 2)
        >>> labels = (x[:, 0] > 0).long()
        >>> model = ELMClassifier(RandomFeatures(in_shape=2, num_features=64, seed=0))
        >>> model.fit(x, labels).score(x, labels) > 0.95
        True
    """

    classes_: Tensor

    def _prepare(self, chunks: _Chunks) -> None:
        labels = []
        for _, y in chunks:
            if y.is_floating_point() or y.ndim != 1:
                raise TypeError(f"class labels must be a 1-d integer tensor, got dtype {y.dtype}, shape {tuple(y.shape)}")
            labels.append(y)
        self.classes_ = torch.unique(torch.cat(labels))
        if self.classes_.numel() < 2:
            raise ValueError(f"need at least 2 classes to fit a classifier, got {self.classes_.tolist()}")

    def _targets(self, y: Tensor) -> Tensor:
        index = torch.searchsorted(self.classes_, y)
        index = index.clamp_max(self.classes_.numel() - 1)
        if not torch.equal(self.classes_[index], y):
            raise ValueError("labels contain classes not seen when fitting")
        return torch.nn.functional.one_hot(index, self.classes_.numel()).to(torch.float64)

    def _num_outputs(self, chunks: _Chunks) -> int:
        return self.classes_.numel()

    def predict(self, X: ArrayLike) -> Tensor:  # noqa: N803
        """Predicted class labels ``(N,)``."""
        return self.classes_[self.decision_function(X).argmax(-1)]

    def score(self, X: ArrayLike, y: ArrayLike) -> float:  # noqa: N803
        """Mean accuracy."""
        return float((self.predict(X) == _as_tensor(y, "y")).double().mean())
