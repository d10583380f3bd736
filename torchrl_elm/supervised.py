"""Supervised ELMs (a frozen feature module + :class:`LstsqHead`) as scikit-learn estimators.

:class:`ELMRegressor` and :class:`ELMClassifier` follow the scikit-learn estimator protocol:
constructor arguments are stored unchanged and validated in ``fit``; ``fit`` learns attributes
with a trailing underscore (``encoder_``, ``head_``, ``n_features_in_``, ``classes_``); outputs
are numpy arrays. So ``clone``, ``Pipeline``, ``cross_val_score`` and ``GridSearchCV`` work, and
``sklearn.utils.estimator_checks.check_estimator`` passes (``tests/test_supervised.py``).

scikit-learn itself is optional (``pip install 'torchrl_elm[sklearn]'``). Without it, this module
still imports and ``fit`` / ``predict`` / ``predict_proba`` / ``score`` work; only
``get_params`` / ``set_params`` (and with them ``clone`` and the model-selection tools) are
missing, and :class:`NotFittedError` / :class:`DataConversionWarning` are local stand-ins for
scikit-learn's.

Beyond scikit-learn's inputs: ``X`` may be a torch tensor; image batches ``(N, C, H, W)`` reach
encoders such as :class:`~torchrl_elm.modules.LRFEncoder` unflattened (uint8 images are mapped
to ``[0, 1]``, the feature modules' rule); and ``fit(batches)`` streams a re-iterable of
``(X, y)`` pairs (a list or a DataLoader) without holding the data in memory.

Examples:
    >>> from sklearn.datasets import load_iris
    >>> from sklearn.model_selection import cross_val_score
    >>> from sklearn.pipeline import make_pipeline
    >>> from sklearn.preprocessing import StandardScaler
    >>> X, y = load_iris(return_X_y=True)
    >>> model = make_pipeline(StandardScaler(), ELMClassifier(num_features=200, random_state=0))
    >>> bool(cross_val_score(model, X, y, cv=3).mean() > 0.9)
    True
"""

from __future__ import annotations

import copy
import math
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import TYPE_CHECKING, Any, Literal, get_args

import numpy as np
import torch
from torch import Tensor

from torchrl_elm.modules.base import FeatureModule
from torchrl_elm.modules.lstsq_head import LstsqHead
from torchrl_elm.modules.random_features import (
    Activation,
    RandomFeatures,
    check_positive_float,
    check_positive_int,
)
from torchrl_elm.ridge_selection import DEFAULT_RIDGE_GRID, validate_grid
from torchrl_elm.solvers import SOLVERS, SolverName

if TYPE_CHECKING:
    from typing_extensions import Self

try:
    from sklearn.base import BaseEstimator, ClassifierMixin, RegressorMixin
    from sklearn.exceptions import DataConversionWarning, NotFittedError
except ImportError:  # scikit-learn is the optional `sklearn` extra: plain stand-ins

    class BaseEstimator:  # type: ignore[no-redef]
        """Stand-in without ``get_params`` / ``set_params`` (they need scikit-learn)."""

    class ClassifierMixin:  # type: ignore[no-redef]
        """Stand-in: ``score`` is the mean accuracy."""

        def score(self, X: Any, y: Any) -> float:  # noqa: N803
            return float(np.mean(self.predict(X) == _as_array(y, "y")))

    class RegressorMixin:  # type: ignore[no-redef]
        """Stand-in: ``score`` is R², averaged uniformly over the outputs."""

        def score(self, X: Any, y: Any) -> float:  # noqa: N803
            y = _as_array(y, "y").astype(np.float64)
            residual = ((y - self.predict(X)) ** 2).sum(0)
            total = ((y - y.mean(0)) ** 2).sum(0)
            return float(np.mean(1 - residual / total))

    class NotFittedError(ValueError, AttributeError):  # type: ignore[no-redef]
        """Raised when ``predict`` runs before ``fit`` (scikit-learn's has the same bases)."""

    class DataConversionWarning(UserWarning):  # type: ignore[no-redef]
        """Warns that ``y`` was reshaped (a column vector where a 1-d array was expected)."""


_ACTIVATIONS = get_args(Activation)


def _as_array(x: Any, name: str) -> np.ndarray:
    """``x`` as a numpy array (a torch tensor via ``.numpy()``); sparse matrices are refused."""
    if isinstance(x, Tensor):
        return x.detach().cpu().numpy()
    if type(x).__module__.startswith("scipy.sparse"):
        raise TypeError(f"{name} is a scipy sparse {type(x).__name__}: ELMs need dense input, e.g. {name}.toarray()")
    return np.asarray(x)


def _reject_complex(a: np.ndarray, name: str) -> None:
    if a.dtype.kind == "c":
        raise ValueError(f"Complex data not supported: {name} has dtype {a.dtype}")


def _check_X(X: Any) -> np.ndarray:  # noqa: N802
    """Validates samples ``(N, *sample_shape)``: float (any width) or uint8, finite, non-empty."""
    x = _as_array(X, "X")
    _reject_complex(x, "X")
    if x.dtype != np.uint8 and x.dtype.kind != "f":
        x = x.astype(np.float64)  # ints, bools, numeric objects; strings raise
    if x.ndim < 2:
        raise ValueError(
            f"Expected a 2D array (or a batch of images), got a {x.ndim}D array of shape {x.shape} instead. "
            "Reshape your data either using X.reshape(-1, 1) if it has a single feature or "
            "X.reshape(1, -1) if it is a single sample."
        )
    if x.shape[0] == 0:
        raise ValueError(f"Found array with 0 sample(s) (shape={x.shape}) while a minimum of 1 is required.")
    if math.prod(x.shape[1:]) == 0:
        raise ValueError(f"Found array with 0 feature(s) (shape={x.shape}) while a minimum of 1 is required.")
    if x.dtype.kind == "f" and not np.isfinite(x).all():
        raise ValueError("X contains NaN or inf")
    return x


def _check_sample_shape(shape: tuple[int, ...], in_shape: tuple[int, ...], who: str) -> None:
    if shape != in_shape:
        raise ValueError(
            f"X has {math.prod(shape)} features, but {who} is expecting {math.prod(in_shape)} features as "
            f"input: samples of shape {shape} instead of {in_shape}"
        )


def _check_random_state(random_state: Any) -> int | np.random.RandomState | None:
    """Validates a scikit-learn ``random_state``: None, a non-negative int or a RandomState."""
    if random_state is None or isinstance(random_state, np.random.RandomState):
        return random_state
    if isinstance(random_state, bool) or not isinstance(random_state, (int, np.integer)):
        raise TypeError(
            f"random_state must be None, an int or a numpy RandomState, got {type(random_state).__name__} "
            f"{random_state!r}"
        )
    if random_state < 0:
        raise ValueError(f"random_state must be non-negative, got {random_state}")
    return int(random_state)


class _Batches:
    """Re-iterable validated ``(X chunk as a tensor, y chunk as an array)`` view of the data."""

    def __init__(self, X: Any, y: Any, batch_size: int, check_y: Callable[[Any], np.ndarray], who: str) -> None:  # noqa: N803
        self._check_y = check_y
        if y is None:
            if hasattr(X, "__array__"):
                raise ValueError(
                    f"{who} requires y to be passed, but the target y is None "
                    "(or pass X as a re-iterable of (X, y) batches)"
                )
            if iter(X) is X:
                raise TypeError(
                    "fit(X) without y needs a re-iterable of (X, y) batches (a list or a DataLoader, "
                    f"not a one-shot {type(X).__name__})"
                )
            self._pairs, self._streamed = X, True
            return
        x, y = _check_X(X), check_y(y)
        if x.shape[0] != y.shape[0]:
            raise ValueError(f"X and y must have the same number of rows, got {x.shape[0]} and {y.shape[0]}")
        self._pairs = [(x[i : i + batch_size], y[i : i + batch_size]) for i in range(0, x.shape[0], batch_size)]
        self._streamed = False

    def __iter__(self) -> Iterator[tuple[Tensor, np.ndarray]]:
        empty = True
        for x, y in self._pairs:
            if self._streamed:
                x, y = _check_X(x), self._check_y(y)
                if x.shape[0] != y.shape[0]:
                    raise ValueError(f"a batch has {x.shape[0]} rows of X but {y.shape[0]} of y")
            empty = False
            yield torch.tensor(x), y  # a copy: read-only arrays (memmaps) are fine
        if empty:
            raise ValueError("fit got no batches")

    def inputs(self) -> Iterable[Tensor]:
        return _Inputs(self)


class _Inputs:
    def __init__(self, batches: _Batches) -> None:
        self._batches = batches

    def __iter__(self) -> Iterator[Tensor]:
        return (x for x, _ in self._batches)


class _ELMEstimator(BaseEstimator):
    """Shared ``fit`` and scoring of :class:`ELMRegressor` and :class:`ELMClassifier`."""

    def __init__(
        self,
        encoder: FeatureModule | None = None,
        *,
        num_features: int = 1000,
        activation: Activation = "tanh",
        random_state: int | np.random.RandomState | None = None,
        ridge: float | Literal["gcv", "loo"] = 1e-3,
        ridge_grid: Sequence[float] = DEFAULT_RIDGE_GRID,
        solver: SolverName = "cholesky",
        batch_size: int = 4096,
    ) -> None:
        self.encoder = encoder
        self.num_features = num_features
        self.activation = activation
        self.random_state = random_state
        self.ridge = ridge
        self.ridge_grid = ridge_grid
        self.solver = solver
        self.batch_size = batch_size

    # -- subclass hooks
    def _check_targets(self, y: Any) -> np.ndarray:
        raise NotImplementedError

    def _prepare(self, batches: _Batches) -> int:
        """Inspects the targets before fitting; returns the number of head outputs."""
        raise NotImplementedError

    def _encode_targets(self, y: np.ndarray) -> Tensor:
        raise NotImplementedError

    # -- fitting
    def _build_encoder(self, sample_shape: tuple[int, ...]) -> FeatureModule:
        check_positive_int(self.num_features, "num_features")
        if self.activation not in _ACTIVATIONS:
            raise ValueError(f"activation must be one of {_ACTIVATIONS}, got {self.activation!r}")
        random_state = _check_random_state(self.random_state)
        if self.encoder is None:
            if not isinstance(random_state, int):  # None: numpy's global RNG, as in scikit-learn
                random_state = int((random_state or np.random).randint(np.iinfo(np.int32).max))
            # float64, as scikit-learn computes: predictions do not depend on how rows are batched
            return RandomFeatures(
                in_shape=sample_shape, num_features=self.num_features, activation=self.activation, seed=random_state
            ).double()
        if not isinstance(self.encoder, FeatureModule):
            raise TypeError(f"encoder must be None or a torchrl_elm FeatureModule, got {type(self.encoder).__name__}")
        return copy.deepcopy(self.encoder)

    def _head_kwargs(self) -> dict[str, Any]:
        if self.ridge not in ("gcv", "loo"):
            check_positive_float(self.ridge, "ridge")
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {self.solver!r}")
        check_positive_int(self.batch_size, "batch_size")
        return {
            "ridge": "gcv" if self.ridge in ("gcv", "loo") else self.ridge,
            "ridge_grid": validate_grid(self.ridge_grid),
            "solver": self.solver,
        }

    def fit(self, X: Any, y: Any = None) -> Self:  # noqa: N803
        """Fits the encoder (if it learns, e.g. H-ELM's autoencoders) and solves the head.

        Args:
            X: samples ``(N, n_features)`` or ``(N, *sample_shape)`` (numpy, torch, array-like),
                or, with ``y=None``, a re-iterable of ``(X, y)`` batches.
            y: targets ``(N,)`` or ``(N, n_outputs)`` (regressor), class labels ``(N,)``
                (classifier).

        Returns:
            self.

        Raises:
            ValueError: for bad data (NaN/inf, empty, 1-d ``X``, mismatched rows, unknown label
                type) or a bad parameter value.
            TypeError: for a parameter or data of the wrong type (sparse ``X``, a non-FeatureModule
                encoder, a one-shot iterator of batches).
        """
        head_kwargs = self._head_kwargs()
        batches = _Batches(X, y, self.batch_size, self._check_targets, type(self).__name__)
        first, _ = next(iter(batches))
        sample_shape = tuple(first.shape[1:])
        encoder = self._build_encoder(sample_shape)
        _check_sample_shape(sample_shape, encoder.in_shape, "the encoder")
        out_features = self._prepare(batches)
        encoder.fit_(batches.inputs())
        head = LstsqHead(in_features=encoder.out_features, out_features=out_features, **head_kwargs)
        with torch.no_grad():
            for xb, yb in batches:
                head.accumulate(encoder.encode(xb), self._encode_targets(yb))
            if self.ridge == "loo":
                data = ((encoder.encode(xb), self._encode_targets(yb)) for xb, yb in batches)
                head.solve_(ridge=head.select_ridge_(method="loo", data=data))
            else:
                head.solve_()
        self.encoder_, self.head_ = encoder, head
        self.n_features_in_ = math.prod(sample_shape)
        return self

    # -- prediction
    def _scores(self, X: Any) -> np.ndarray:  # noqa: N803
        """Head outputs ``(N, m)`` as float64."""
        if not hasattr(self, "head_"):
            raise NotFittedError(f"This {type(self).__name__} instance is not fitted yet: call fit() first")
        x = _check_X(X)
        _check_sample_shape(tuple(x.shape[1:]), self.encoder_.in_shape, type(self).__name__)
        with torch.no_grad():
            out = [
                self.head_.predict(self.encoder_.encode(torch.tensor(x[i : i + self.batch_size])).double())
                for i in range(0, x.shape[0], self.batch_size)
            ]
        return torch.cat(out).numpy()


class ELMRegressor(RegressorMixin, _ELMEstimator):
    """Least-squares regression on frozen ELM features; a scikit-learn regressor.

    Args:
        encoder: None (default) builds, at ``fit``, ``RandomFeatures(in_shape=<sample shape of
            X>, num_features=num_features, activation=activation, seed=<from random_state>)``.
            Or any :class:`~torchrl_elm.modules.FeatureModule` (``HELMEncoder``, ``LRFEncoder``
            …): ``fit`` fits a deep copy (``encoder_``), so the argument itself stays unfitted
            and ``clone`` gives an independent estimator. ``num_features``, ``activation`` and
            ``random_state`` are then ignored (the module carries its own width and seed).
        num_features: hidden units of the default encoder.
        activation: its activation, ``"tanh"``, ``"sigmoid"``, ``"relu"``, ``"rbf"`` or
            ``"linear"``.
        random_state: seed of the default encoder's weights: an int for reproducible fits, a
            numpy ``RandomState``, or None (a fresh draw from numpy's global RNG at every fit).
        ridge: λ of the head (on the normalised Gram ``G/n``), or ``"gcv"`` / ``"loo"`` to select
            it from ``ridge_grid`` (LOO streams a second pass over the data).
        ridge_grid: the candidates for ``"gcv"`` / ``"loo"``.
        solver: the head's solver, ``"cholesky"``, ``"eigh"`` or ``"pinv"``.
        batch_size: rows per chunk when ``X`` is in memory (bounds the encoder's memory).

    Attributes:
        encoder_: the fitted feature module.
        head_: the fitted :class:`LstsqHead` (``head_.beta``, ``head_.selected_ridge``).
        n_features_in_: values per sample seen by ``fit`` (the product of the sample shape).
        n_outputs_: target columns; ``predict`` returns ``(N,)`` when ``y`` was 1-d.

    Examples:
        >>> import numpy as np
        >>> x = np.linspace(-1, 1, 200)[:, None]
        >>> model = ELMRegressor(num_features=50, ridge=1e-6, random_state=0).fit(x, np.sin(3 * x[:, 0]))
        >>> model.predict(x[:3]).shape, model.score(x, np.sin(3 * x[:, 0])) > 0.99
        ((3,), True)
    """

    n_outputs_: int

    def _check_targets(self, y: Any) -> np.ndarray:
        y = _as_array(y, "y")
        _reject_complex(y, "y")
        y = y.astype(np.float64)
        if y.ndim not in (1, 2):
            raise ValueError(f"y must be 1-d or 2-d, got shape {y.shape}")
        if not np.isfinite(y).all():
            raise ValueError("y contains NaN or inf")
        return y

    def _prepare(self, batches: _Batches) -> int:
        _, y = next(iter(batches))
        self._y_1d = y.ndim == 1
        self.n_outputs_ = 1 if self._y_1d else y.shape[1]
        return self.n_outputs_

    def _encode_targets(self, y: np.ndarray) -> Tensor:
        return torch.from_numpy(y.reshape(y.shape[0], -1))

    def predict(self, X: Any) -> np.ndarray:  # noqa: N803
        """Predictions ``(N,)`` or ``(N, n_outputs)``, the shape of the training targets."""
        out = self._scores(X)
        return out[:, 0] if self._y_1d else out

    def __sklearn_tags__(self):
        """scikit-learn's tags, with multi-output targets supported."""
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags


class ELMClassifier(ClassifierMixin, _ELMEstimator):
    """Classification by least squares on one-hot targets; a scikit-learn classifier.

    One head output per class (one-vs-rest indicators, ridge-regularised); ``predict`` is the
    class of the largest output. Labels may be any sortable values: ints, strings, bools.

    ``predict_proba`` is the **softmax** of the outputs. It is a monotone map of the scores
    (``argmax`` agrees with ``predict``; for two classes it is ``sigmoid(decision_function)``),
    not a calibrated probability: the outputs estimate class indicators in about ``[0, 1]``, so
    the softmax is flat (a confident 10-class row peaks near 0.23). For calibrated probabilities
    wrap the classifier in ``sklearn.calibration.CalibratedClassifierCV``.

    The arguments are those of :class:`ELMRegressor`; fitted attributes too, with ``classes_``
    (the sorted labels) instead of ``n_outputs_``.

    Examples:
        >>> import numpy as np
        >>> x = np.random.default_rng(0).normal(size=(300, 2))
        >>> labels = np.where(x[:, 0] > 0, "right", "left")
        >>> model = ELMClassifier(num_features=64, random_state=0).fit(x, labels)
        >>> model.classes_.tolist(), model.score(x, labels) > 0.95
        (['left', 'right'], True)
        >>> model.predict_proba(x[:2]).sum(1).round(6).tolist()
        [1.0, 1.0]
    """

    classes_: np.ndarray

    def _check_targets(self, y: Any) -> np.ndarray:
        y = _as_array(y, "y")
        _reject_complex(y, "y")
        if y.ndim == 2 and y.shape[1] == 1:
            warnings.warn(
                "A column-vector y was passed when a 1d array was expected. Please change the shape "
                "of y to (n_samples,), for example using ravel().",
                DataConversionWarning,
                stacklevel=4,
            )
            y = y.ravel()
        if y.ndim != 1:
            raise ValueError(f"y should be a 1d array of class labels, got an array of shape {y.shape} instead")
        if y.dtype.kind == "f":
            if not np.isfinite(y).all():
                raise ValueError("y contains NaN or inf")
            if not np.array_equal(y, np.round(y)):
                raise ValueError(
                    "Unknown label type: continuous (y has non-integer values such as "
                    f"{y[y != np.round(y)][0]!r}); a classifier needs discrete class labels"
                )
        return y

    def _prepare(self, batches: _Batches) -> int:
        classes = np.unique(np.concatenate([y for _, y in batches]))
        if classes.size < 2:
            raise ValueError(f"need at least 2 classes to fit a classifier, got 1 class: {classes.tolist()}")
        self.classes_ = classes
        return classes.size

    def _encode_targets(self, y: np.ndarray) -> Tensor:
        index = np.searchsorted(self.classes_, y)  # every label is in classes_ (from all batches)
        return torch.nn.functional.one_hot(torch.from_numpy(index), self.classes_.size).double()

    def decision_function(self, X: Any) -> np.ndarray:  # noqa: N803
        """Head outputs ``(N, n_classes)``; for two classes ``(N,)``, output 1 minus output 0."""
        scores = self._scores(X)
        return scores[:, 1] - scores[:, 0] if self.classes_.size == 2 else scores

    def predict(self, X: Any) -> np.ndarray:  # noqa: N803
        """Predicted labels ``(N,)``: the class of the largest output."""
        scores = self._scores(X)
        return self.classes_[scores.argmax(1)]

    def predict_log_proba(self, X: Any) -> np.ndarray:  # noqa: N803
        """Log of :meth:`predict_proba` ``(N, n_classes)``: log-softmax of the outputs."""
        scores = self._scores(X)
        scores -= scores.max(1, keepdims=True)
        return scores - np.log(np.exp(scores).sum(1, keepdims=True))

    def predict_proba(self, X: Any) -> np.ndarray:  # noqa: N803
        """Softmax of the outputs ``(N, n_classes)``, rows summing to 1 (see the class docstring)."""
        return np.exp(self.predict_log_proba(X))
