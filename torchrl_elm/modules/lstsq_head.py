"""LstsqHead: a linear output layer whose weights β are solved in closed form."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Literal

import torch
import torch.distributed as dist
import torch.nn.functional as F
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey
from torch import Tensor

from torchrl_elm import ridge_selection as rs
from torchrl_elm.modules.normal_equations import NormalEquations
from torchrl_elm.solvers import SOLVERS, KernelRidgeFactor, RidgeFactor, SolverName, all_finite


def _check_positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return float(value)


def _stats_view(name: str, doc: str) -> property:
    """A read-only property returning the buffer ``name`` of ``self.stats``."""
    return property(lambda self: getattr(self.stats, name), doc=doc)


class LstsqHead(TensorDictModuleBase):
    """Linear map ``features → outputs`` whose β is solved by regularised least squares.

    The head owns β and, in :attr:`stats` (a :class:`NormalEquations`, in ``stats_dtype``,
    float64 by default), the streaming sufficient statistics of the normal equations:
    ``gram = Σ w φφᵀ``, ``rhs = Σ w φ t``, the target energy ``Σ w t²`` and the sample weights,
    also readable as ``head.gram`` etc. Memory is O(K·L²) whatever the number of samples.
    :meth:`solve_` minimises, for each output group k,

        (1/n) Σ_i w_i (φ_iᵀβ_k − t_ik)² + λ Σ_j d_j (β_jk − β⁰_jk)²

    where n is the total sample weight (so rarely-taken actions shrink towards their prior),
    ``d_j = 1`` for features and ``bias_ridge_ratio`` for the bias entry, and β⁰ is the current β
    when ``prior=True`` (the LS-DQN Bayesian prior, ELM_SPEC §5.3), else 0.

    With ``per_output=True`` every output column has its own statistics (K = out_features): the
    Q-learning layout, where a transition only informs the action that was taken
    (``accumulate(phi, y, action=a)``). Otherwise all outputs share one Gram matrix (K = 1).
    :meth:`add_rows_` and :meth:`remove_rows_` move rows in and out of the Gram alone, so that
    it can follow a replay buffer's contents while fitted-Q re-accumulates only the targets.

    Args:
        in_features: feature dimension L.
        out_features: number of outputs m (actions for Q-learning).
        per_output: keep statistics per output column (per action).
        bias: append a constant-1 feature.
        ridge: λ relative to the normalised Gram ``G/n``, or ``"gcv"`` to choose it at every
            solve by generalised cross-validation over ``ridge_grid``.
        ridge_grid: candidate ridges for ``"gcv"`` and :meth:`select_ridge_`.
        bias_ridge_ratio: the bias entry's share of λ (``d_bias``).
        solver: ``"cholesky"`` (default; larger ridge then eigh on failure), ``"eigh"`` or
            ``"pinv"`` (Moore–Penrose, ignores λ; entries below ``rcond``·max are dropped).
        rcond: relative eigenvalue cut-off of the eigh/pinv solvers.
        prior: solve towards the previous β instead of 0.
        stats_dtype: dtype of the statistics and of β.
        kernel_rows: while no output group holds more rows than this, :attr:`stats` keeps the
            rows instead of forming their Gram and :meth:`solve_` factors each group's N×N
            kernel (the dual form, :class:`~torchrl_elm.solvers.KernelRidgeFactor`): O(N²L)
            instead of O(N·L²) for the Gram and O(L³) for its Cholesky, the same β. Default
            (None): half the features; 0: always the Gram. Only for the ``"cholesky"`` solver
            with a fixed ridge (the others read the Gram).
        in_key: features key. out_key: output key.

    Examples:
        >>> from tensordict import TensorDict
        >>> head = LstsqHead(in_features=3, out_features=2, in_key="hidden")
        >>> phi = torch.randn(100, 3)
        >>> head.accumulate(phi, phi @ torch.tensor([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]))
        LstsqHead(...)
        >>> head.solve_(ridge=1e-8)
        LstsqHead(...)
        >>> head(TensorDict(hidden=torch.tensor([1.0, 2.0, 3.0]))).get("action_value").round(decimals=3)
        tensor([4., 5.])
    """

    def __init__(
        self,
        *,
        in_features: int,
        out_features: int,
        per_output: bool = False,
        bias: bool = True,
        ridge: float | Literal["gcv"] = 1e-3,
        ridge_grid: Sequence[float] = rs.DEFAULT_RIDGE_GRID,
        bias_ridge_ratio: float = 1.0,
        solver: SolverName = "cholesky",
        rcond: float = 1e-12,
        prior: bool = False,
        stats_dtype: torch.dtype = torch.float64,
        kernel_rows: int | None = None,
        in_key: NestedKey = "hidden",
        out_key: NestedKey = "action_value",
    ) -> None:
        super().__init__()
        for name, value in (("in_features", in_features), ("out_features", out_features)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive int, got {value!r}")
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        if not isinstance(stats_dtype, torch.dtype) or not stats_dtype.is_floating_point:
            raise TypeError(f"stats_dtype must be a floating torch.dtype, got {stats_dtype!r}")
        self.in_keys = [in_key]
        self.out_keys = [out_key]
        self.in_features = in_features
        self.out_features = out_features
        self.per_output = bool(per_output)
        self.bias = bool(bias)
        self.ridge = self._check_ridge(ridge)
        self.ridge_grid = rs.validate_grid(ridge_grid)
        self.bias_ridge_ratio = _check_positive("bias_ridge_ratio", bias_ridge_ratio)
        self.solver = solver
        self.rcond = _check_positive("rcond", rcond)
        self.prior = bool(prior)
        width = in_features + int(self.bias)
        groups, cols = (out_features, 1) if self.per_output else (1, out_features)
        if kernel_rows is None:
            kernel_rows = width // 2
        if isinstance(kernel_rows, bool) or not isinstance(kernel_rows, int) or kernel_rows < 0:
            raise ValueError(f"kernel_rows must be None or a non-negative int, got {kernel_rows!r}")
        if solver != "cholesky" or self.ridge == "gcv":
            kernel_rows = 0  # those solves read the Gram
        self.stats = NormalEquations(
            in_features=in_features, groups=groups, outputs=cols, bias=self.bias, dtype=stats_dtype,
            hold_rows=kernel_rows,
        )
        self.register_buffer("beta", torch.zeros(width, out_features, dtype=stats_dtype))
        self.register_buffer("selected_ridge", torch.full((), float("nan"), dtype=stats_dtype))
        # Factor of the last solve, reused while the Gram is unchanged (fitted-Q iterations).
        self._factor: tuple[tuple, RidgeFactor | KernelRidgeFactor] | None = None

    def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs) -> None:
        # State dicts from before the statistics moved into ``stats`` hold them at the top level.
        for name in NormalEquations.BUFFERS:
            if prefix + name in state_dict:
                state_dict[f"{prefix}stats.{name}"] = state_dict.pop(prefix + name)
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)

    @staticmethod
    def _check_ridge(ridge: float | str) -> float | str:
        if ridge == "gcv":
            return ridge
        if isinstance(ridge, str):
            raise ValueError(f"ridge must be a positive number or 'gcv', got {ridge!r}")
        return _check_positive("ridge", ridge)

    @property
    def stats_dtype(self) -> torch.dtype:
        return self.stats.dtype

    gram = _stats_view("gram", "``(K, L', L')`` ``Σ w φφᵀ`` of :attr:`stats`.")
    rhs = _stats_view("rhs", "``(K, L', c)`` ``Σ w φ t`` of :attr:`stats`.")
    sq_targets = _stats_view("sq_targets", "``(K,)`` ``Σ w t²`` of :attr:`stats`.")
    group_weight = _stats_view("group_weight", "``(K,)`` ``Σ w`` per group of :attr:`stats`.")
    total_weight = _stats_view("total_weight", "``Σ w`` over all rows of :attr:`stats`.")

    # ------------------------------------------------------------------ prediction
    def predict(self, features: Tensor, beta: Tensor | None = None) -> Tensor:
        """``(*batch, L) → (*batch, m)`` in the features' dtype, with ``beta`` (default: own β)."""
        self._check_features(features)
        weight = (self.beta if beta is None else beta).to(features.dtype)
        # linear() with an (m, L) contiguous weight: several times faster than φ @ β for few outputs.
        return F.linear(
            features, weight[: self.in_features].T.contiguous(), weight[self.in_features] if self.bias else None
        )

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict.set(self.out_keys[0], self.predict(tensordict.get(self.in_keys[0])))
        return tensordict

    # ------------------------------------------------------------------ statistics
    def _check_features(self, features: Tensor) -> None:
        if not isinstance(features, Tensor):
            raise TypeError(f"features must be a torch.Tensor, got {type(features).__name__}")
        if not features.is_floating_point():
            raise TypeError(f"features must be floating point, got dtype {features.dtype}")
        if features.ndim < 1 or features.shape[-1] != self.in_features:
            raise ValueError(f"features must have shape (..., {self.in_features}), got {tuple(features.shape)}")

    def action_index(self, action: Tensor, batch_shape: torch.Size) -> Tensor:
        """Validates ``action`` (indices or one-hot) for ``batch_shape`` rows; returns flat indices."""
        if not isinstance(action, Tensor):
            raise TypeError(f"action must be a torch.Tensor, got {type(action).__name__}")
        m = self.out_features
        if m > 1 and action.shape == (*batch_shape, m):
            if action.is_floating_point() or ((action != 0) & (action != 1)).any() or (action.sum(-1) != 1).any():
                raise ValueError("one-hot action must hold exactly one 1 per row")
            action = action.to(torch.long).argmax(-1)
        elif action.shape == (*batch_shape, 1):
            action = action[..., 0]
        if action.shape != batch_shape:
            raise ValueError(
                f"action must have shape {tuple(batch_shape)} (indices) or {(*batch_shape, m)} "
                f"(one-hot), got {tuple(action.shape)}"
            )
        if action.is_floating_point() or action.dtype == torch.bool:
            raise TypeError(f"action indices must be integers, got dtype {action.dtype}")
        if action.numel() and (action.min() < 0 or action.max() >= m):
            raise ValueError(f"action indices must lie in [0, {m}), got range [{int(action.min())}, {int(action.max())}]")
        return action.reshape(-1)

    def _rows(
        self, features: Tensor, action: Tensor | None, weight: Tensor | None
    ) -> tuple[Tensor, Tensor | None, Tensor | None]:
        """Validates a chunk's features, action and weight; returns them flat, for :attr:`stats`."""
        self._check_features(features)
        batch_shape = features.shape[:-1]
        index = None
        if action is not None:
            if not self.per_output:
                raise ValueError("action= needs a head built with per_output=True")
            index = self.action_index(action, batch_shape)
        if weight is not None:
            if not isinstance(weight, Tensor) or weight.shape != batch_shape:
                raise ValueError(
                    f"weight must be a tensor of shape {tuple(batch_shape)}, got "
                    f"{tuple(weight.shape) if isinstance(weight, Tensor) else type(weight).__name__}"
                )
            weight = weight.reshape(-1)
        return features.reshape(-1, self.in_features), index, weight

    def accumulate(
        self,
        features: Tensor,
        targets: Tensor,
        action: Tensor | None = None,
        weight: Tensor | None = None,
        *,
        targets_only: bool = False,
    ) -> LstsqHead:
        """Adds a chunk of ``(features, targets)`` to the sufficient statistics.

        With ``targets_only=True`` only the target statistics (``rhs``, ``Σ w t²``) are added:
        the Gram of these rows must already be in (see :meth:`reset_targets_`,
        :meth:`add_rows_`). Fitted-Q iterations over fixed data use this to keep the Gram and
        its factor; ``Φᵀt`` is then formed in the features' dtype (float32 features are not
        copied to float64), 8192 rows at a time (:meth:`NormalEquations.add_targets_`).

        Args:
            features: ``(*batch, L)`` floating point.
            targets: ``(*batch, m)`` (or ``(*batch,)`` when m == 1); with ``action``, the
                target of the taken output only: ``(*batch,)`` or ``(*batch, 1)``.
            action: optional ``(*batch,)`` indices or ``(*batch, m)`` one-hot (``per_output``
                heads only): each row then informs only its own output's statistics.
            weight: optional ``(*batch,)`` non-negative sample weights.
        """
        phi, index, weight = self._rows(features, action, weight)
        batch_shape = features.shape[:-1]
        if not isinstance(targets, Tensor):
            raise TypeError(f"targets must be a torch.Tensor, got {type(targets).__name__}")
        if not targets.is_floating_point():
            raise TypeError(f"targets must be floating point, got dtype {targets.dtype}")
        if action is not None:
            if targets.shape == (*batch_shape, 1):
                targets = targets[..., 0]
            expected, columns = tuple(batch_shape), 1
        else:
            if targets.shape == batch_shape and self.out_features == 1:
                targets = targets[..., None]
            expected, columns = (*batch_shape, self.out_features), self.out_features
        if tuple(targets.shape) != expected:
            raise ValueError(f"targets must have shape {expected}, got {tuple(targets.shape)}")
        t = targets.reshape(phi.shape[0], columns)
        if targets_only:
            self.stats.add_targets_(phi, t, index=index, weight=weight)
        else:
            self.stats.add_rows_(phi, t, index=index, weight=weight)
        return self

    def add_rows_(self, features: Tensor, action: Tensor | None = None, weight: Tensor | None = None) -> LstsqHead:
        """Adds rows to the Gram and the weights only, no targets (float64 products).

        For a Gram that follows a replay buffer: rows enter here and leave by :meth:`remove_rows_`;
        each solve adds their targets by ``accumulate(..., targets_only=True)`` after
        :meth:`reset_targets_`. Arguments and validation are those of :meth:`accumulate`.

        Examples:
            >>> head = LstsqHead(in_features=2, out_features=2, per_output=True)
            >>> old, new = torch.randn(50, 2), torch.randn(50, 2)
            >>> head.add_rows_(old, torch.zeros(50, dtype=torch.long)).add_rows_(new, torch.ones(50, dtype=torch.long))
            LstsqHead(...)
            >>> head.remove_rows_(old, torch.zeros(50, dtype=torch.long)).group_weight
            tensor([ 0., 50.], dtype=torch.float64)
        """
        phi, index, weight = self._rows(features, action, weight)
        self.stats.add_rows_(phi, index=index, weight=weight)
        return self

    def remove_rows_(self, features: Tensor, action: Tensor | None = None, weight: Tensor | None = None) -> LstsqHead:
        """Subtracts rows added by :meth:`add_rows_` or :meth:`accumulate` from the Gram and the weights.

        The same rows, actions and weights undo the addition up to rounding; the next :meth:`solve_`
        refactors. A removal that would leave a group's weight negative is a ``ValueError``.

        Examples:
            >>> head = LstsqHead(in_features=1, out_features=1, bias=False)
            >>> rows = torch.tensor([[1.0], [3.0]])
            >>> head.add_rows_(rows).remove_rows_(rows[:1]).gram
            tensor([[[9.]]], dtype=torch.float64)
        """
        phi, index, weight = self._rows(features, action, weight)
        self.stats.remove_rows_(phi, index=index, weight=weight)
        return self

    def reset_stats(self) -> LstsqHead:
        """Forgets all accumulated data (β is kept)."""
        self.stats.reset_()
        return self

    def reset_targets_(self) -> LstsqHead:
        """Forgets the target statistics only, keeping the Gram (and its cached factor)."""
        self.stats.reset_targets_()
        return self

    def decay_stats_(self, factor: float) -> LstsqHead:
        """Multiplies the statistics by ``factor`` ∈ (0, 1] (online mode's forgetting).

        The ridge is applied to the normalised Gram at solve time, so it stays constant under
        decay (no covariance wind-up, ELM_SPEC §2).
        """
        self.stats.decay_(factor)
        return self

    def all_reduce_stats_(
        self, group: dist.ProcessGroup | None = None, *, part: Literal["all", "gram", "targets"] = "all"
    ) -> LstsqHead:
        """Sums the statistics over ``torch.distributed`` ranks; a no-op when not initialised.

        Each rank accumulates its share of the data, the sums add up, and every rank's
        :meth:`solve_` then gives the β of one process fed all of it. ``part`` is that of
        :meth:`NormalEquations.all_reduce_`.
        """
        self.stats.all_reduce_(group, part=part)
        return self

    # ------------------------------------------------------------------ solving
    def _penalty_shape(self) -> Tensor:
        d = self.beta.new_ones(self.stats.width)
        if self.bias:
            d[-1] = self.bias_ridge_ratio
        return d

    def _prior_stack(self) -> Tensor:
        """β as the solver's ``(K, L', c)`` layout."""
        return self.beta.T[:, :, None] if self.per_output else self.beta[None]

    def _require_data(self) -> None:
        if float(self.total_weight) <= 0:
            raise ValueError("LstsqHead has no data: call accumulate() before solve_()")

    def solve_(
        self,
        ridge: float | Literal["gcv"] | None = None,
        *,
        solver: SolverName | None = None,
        prior: bool | None = None,
    ) -> LstsqHead:
        """Solves β from the accumulated statistics (arguments override the constructor's)."""
        self._require_data()
        ridge = self.ridge if ridge is None else self._check_ridge(ridge)
        solver = self.solver if solver is None else solver
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        use_prior = self.prior if prior is None else bool(prior)
        if ridge == "gcv":
            ridge = self.select_ridge_(prior=use_prior)
        n = self.total_weight
        key = (self.stats.gram_version, float(ridge), solver, self.rcond, self.beta.device, self.stats_dtype)
        if self._factor is None or self._factor[0] != key:
            held = self.stats.held_rows() if solver == "cholesky" else None
            if held is not None:  # few rows per group: the kernel (dual) form, the Gram never formed
                scale = 1.0 / math.sqrt(float(n))  # the system is G/n + λD
                factor = KernelRidgeFactor([r * scale for r in held], ridge * self._penalty_shape())
            else:
                if not all_finite(self.gram):
                    raise ValueError(f"the Gram matrix overflowed {self.gram.dtype} (its entries are not finite): "
                                     "the features are too large; scale or standardise them")
                factor = RidgeFactor(self.gram, ridge * self._penalty_shape(), solver=solver, scale=1.0 / float(n),
                                     rcond=self.rcond)
            self._factor = (key, factor)
        prior_stack = self._prior_stack() if use_prior else None
        solution = self._factor[1].solve(self.rhs / n, prior_stack)
        self.beta.copy_(solution[..., 0].T if self.per_output else solution[0])
        return self

    def select_ridge_(
        self,
        grid: Sequence[float] | None = None,
        *,
        method: rs.RidgeSelection = "gcv",
        data: Iterable[tuple[Tensor, ...]] | None = None,
        prior: bool | None = None,
    ) -> float:
        """Chooses λ from ``grid`` by GCV (from the statistics alone) or exact LOO.

        ``"loo"`` needs the rows themselves: ``data`` re-yields exactly the chunks that were
        accumulated, as ``(features, targets)`` or ``(features, targets, action, weight)``
        tuples (streamed: the LOO error is a sum over rows). The choice is stored in
        ``selected_ridge`` and returned; :meth:`solve_` is not called.
        """
        self._require_data()
        grid = self.ridge_grid if grid is None else rs.validate_grid(grid)
        use_prior = self.prior if prior is None else bool(prior)
        spec = rs.spectrum(
            self.gram, self.rhs, self.sq_targets, self.group_weight, self._penalty_shape(),
            self._prior_stack() if use_prior else None,
        )
        mus = torch.tensor(grid, dtype=self.stats_dtype, device=self.gram.device) * self.total_weight
        if method == "gcv":
            scores = rs.gcv_scores(spec, mus)
        elif method == "loo":
            if data is None:
                raise ValueError("method='loo' needs data=: the accumulated (features, targets) chunks")
            scores = sum(rs.loo_scores(spec, mus, self._group_rows(*chunk)) for chunk in data)
            if not isinstance(scores, Tensor):
                raise ValueError("method='loo' got data= that yielded no chunks")
        else:
            raise ValueError(f"method must be 'gcv' or 'loo', got {method!r}")
        chosen = rs.select_ridge(scores, grid)
        self.selected_ridge.fill_(chosen)
        return chosen

    def _group_rows(
        self, features: Tensor, targets: Tensor, action: Tensor | None = None, weight: Tensor | None = None
    ) -> list[tuple[Tensor, Tensor]]:
        """Weighted, augmented rows per output group, mirroring :meth:`accumulate`."""
        phi, index, weight = self._rows(features, action, weight)
        return self.stats.group_rows(phi, targets.reshape(phi.shape[0], -1), index=index, weight=weight)

    def extra_repr(self) -> str:
        return (
            f"in_features={self.in_features}, out_features={self.out_features}, "
            f"per_output={self.per_output}, ridge={self.ridge}, solver={self.solver!r}"
        )
