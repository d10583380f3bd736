"""NormalEquations: streaming sufficient statistics of grouped, weighted least squares."""

from __future__ import annotations

from typing import Literal

import torch
import torch.distributed as dist
from torch import Tensor, nn

from torchrl_elm.distributed import collective

CHUNK_ROWS = 8192
"""Rows per product: bounds the temporary copies whatever the number of rows."""

_REMOVAL_RTOL = 1e-9


def _check_finite(name: str, x: Tensor) -> None:
    # One reduction instead of an elementwise mask: any NaN/inf makes the sum non-finite. So can
    # finite values whose sum overflows x's dtype: those are only rejected if float64 overflows too.
    if torch.isfinite(x.sum()):
        return
    bad = int((~torch.isfinite(x)).sum())
    if bad:
        raise ValueError(f"{name} contain NaN or inf ({bad} of {x.numel()} entries)")
    if not torch.isfinite(x.sum(dtype=torch.float64)):
        raise ValueError(f"{name} are too large to sum in float64 (largest magnitude {float(x.abs().max()):.3g})")


class NormalEquations(nn.Module):
    """Per-group sums ``Σ w φφᵀ``, ``Σ w φtᵀ``, ``Σ w ‖t‖²`` and ``Σ w`` over weighted rows.

    A row is a feature vector φ ∈ ℝᴸ, followed by a constant 1 when ``bias`` (width
    L' = L + 1; callers never build that column), with targets t ∈ ℝᶜ and a weight w ≥ 0
    (default 1). It informs one group (``index``) or, with ``index=None``, every group; its
    targets then hold every group's c columns side by side, ``(N, K·c)``. The buffers, in
    ``dtype`` and in the ``state_dict``:

    * ``gram`` ``(K, L', L')``, ``rhs`` ``(K, L', c)``, ``sq_targets`` ``(K,)``,
      ``group_weight`` ``(K,)``;
    * ``total_weight`` ``()``: Σ w with each row counted once, whatever groups it informs.

    The Gram follows the rows through :meth:`add_rows_` and :meth:`remove_rows_`, which form
    their products in ``dtype`` (float64 by default), so removing rows undoes adding them up
    to rounding: a replay buffer keeps the Gram in step with its contents.
    :meth:`add_targets_` adds the target statistics alone (fitted-Q re-targets fixed rows): it
    forms ``Φᵀ(w t)`` in the features' dtype (at least float32, so float32 features are never
    copied to float64), ``CHUNK_ROWS`` rows at a time, and sums the chunks into the buffers.
    :attr:`gram_version` changes whenever ``gram`` does, so a factorisation can be cached on it.

    With ``hold_rows=R`` the rows themselves are kept, and their Gram not formed, while no group
    holds more than R of them (:meth:`held_rows`): a solver that works from the rows (the kernel
    form, :class:`~torchrl_elm.solvers.KernelRidgeFactor`) then never pays the O(N·L²) products.
    Reading ``gram`` — and all-reducing or removing rows — forms the Gram of the held rows first
    and ends the holding until :meth:`reset_`; the statistics are the same either way. Decaying
    scales the held rows, and a ``state_dict`` saves them in place of the Gram.

    Args:
        in_features: feature dimension L.
        groups: number of groups K (one per action for Q-learning).
        outputs: target columns per group c.
        bias: append the constant-1 feature.
        dtype: floating dtype of the statistics.
        hold_rows: the most rows per group to keep instead of their Gram (0: none).

    Examples:
        >>> stats = NormalEquations(in_features=2, groups=2)
        >>> phi = torch.tensor([[1.0, 0.0], [0.0, 2.0], [3.0, 1.0]])
        >>> stats.add_rows_(phi, torch.ones(3, 1), index=torch.tensor([0, 1, 1]))
        NormalEquations(in_features=2, groups=2, outputs=1, bias=True)
        >>> stats.gram[1]
        tensor([[9., 3., 3.],
                [3., 5., 3.],
                [3., 3., 2.]], dtype=torch.float64)
        >>> stats.remove_rows_(phi[2:], index=torch.tensor([1])).gram[1]
        tensor([[0., 0., 0.],
                [0., 4., 2.],
                [0., 2., 1.]], dtype=torch.float64)
        >>> stats.group_weight, stats.total_weight
        (tensor([1., 1.], dtype=torch.float64), tensor(2., dtype=torch.float64))
    """

    BUFFERS: tuple[str, ...] = ("gram", "rhs", "sq_targets", "group_weight", "total_weight")
    GRAM_BUFFERS: tuple[str, ...] = ("gram", "group_weight", "total_weight")
    """What :meth:`add_rows_` and :meth:`remove_rows_` move; the rest are the target statistics."""
    TARGET_BUFFERS: tuple[str, ...] = ("rhs", "sq_targets")

    def __init__(
        self,
        *,
        in_features: int,
        groups: int = 1,
        outputs: int = 1,
        bias: bool = True,
        dtype: torch.dtype = torch.float64,
        hold_rows: int = 0,
    ) -> None:
        super().__init__()
        for name, value in (("in_features", in_features), ("groups", groups), ("outputs", outputs)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive int, got {value!r}")
        if isinstance(hold_rows, bool) or not isinstance(hold_rows, int) or hold_rows < 0:
            raise ValueError(f"hold_rows must be a non-negative int, got {hold_rows!r}")
        if not isinstance(dtype, torch.dtype) or not dtype.is_floating_point:
            raise TypeError(f"dtype must be a floating torch.dtype, got {dtype!r}")
        self.in_features = in_features
        self.groups = groups
        self.outputs = outputs
        self.bias = bool(bias)
        width = in_features + int(self.bias)
        self.register_buffer("gram", torch.zeros(groups, width, width, dtype=dtype))
        self.register_buffer("rhs", torch.zeros(groups, width, outputs, dtype=dtype))
        self.register_buffer("sq_targets", torch.zeros(groups, dtype=dtype))
        self.register_buffer("group_weight", torch.zeros(groups, dtype=dtype))
        self.register_buffer("total_weight", torch.zeros((), dtype=dtype))
        self._gram_version = 0
        self.hold_rows = hold_rows
        self._held: list[list[Tensor]] | None = None  # per group: rows whose products are not in the Gram
        self._start_holding()

    # ------------------------------------------------------------------ the Gram and the held rows
    @property
    def gram(self) -> Tensor:
        """``(K, L', L')`` ``Σ w φφᵀ`` over every row added (the held rows' products formed first)."""
        buffers = self.__dict__.get("_buffers", {})
        if "gram" not in buffers:  # nn.Module asks while registering the buffer
            raise AttributeError("gram")
        self._form_held_gram()
        return buffers["gram"]

    def _start_holding(self) -> None:
        self._held = [[] for _ in range(self.groups)] if self.hold_rows else None

    def held_rows(self) -> list[Tensor] | None:
        """Each group's rows ``√w [φ, 1]`` (in ``dtype``) while the Gram is not formed, else None.

        Examples:
            >>> stats = NormalEquations(in_features=1, groups=2, hold_rows=4)
            >>> stats.add_rows_(torch.tensor([[2.0], [3.0]]), index=torch.tensor([1, 1])).held_rows()[1]
            tensor([[2., 1.],
                    [3., 1.]], dtype=torch.float64)
            >>> stats.gram[1]  # formed on first read; the holding ends
            tensor([[13.,  5.],
                    [ 5.,  2.]], dtype=torch.float64)
            >>> stats.held_rows() is None
            True
        """
        if self._held is None:
            return None
        for k, chunks in enumerate(self._held):
            if len(chunks) != 1:
                self._held[k] = [torch.cat(chunks) if chunks else self._gram_sum.new_zeros(0, self.width)]
        return [chunks[0] for chunks in self._held]

    def _form_held_gram(self) -> None:
        """Adds the held rows' products to the Gram and stops holding (the statistics are unchanged)."""
        rows, self._held = self.held_rows(), None
        for k, r in enumerate(rows or []):
            for start in range(0, r.shape[0], CHUNK_ROWS):
                chunk = r[start : start + CHUNK_ROWS]
                self._gram_sum[k].addmm_(chunk.T, chunk)  # in place, as _update_gram adds rows

    @property
    def _gram_sum(self) -> Tensor:
        """The Gram buffer as it stands, without the held rows."""
        return self._buffers["gram"]

    def _save_to_state_dict(self, destination, prefix, keep_vars) -> None:
        """While rows are held, the ``state_dict`` holds them (``held_rows.<k>``) and an empty
        ``gram``: the Gram buffer is all zeros then, and K·L'² entries can be far more than the
        rows (6,400 features, 3 actions: 1 GB against 26 MB for 500 rows). Loading it holds
        the rows again, or forms their Gram where the module holds none."""
        super()._save_to_state_dict(destination, prefix, keep_vars)
        rows = self.held_rows()
        if rows is not None:
            destination[prefix + "gram"] = self._gram_sum.new_zeros(0)
            for k, r in enumerate(rows):
                destination[f"{prefix}held_rows.{k}"] = r

    @property
    def gram_version(self) -> int:
        """A counter that changes with every change of ``gram`` (loading a state_dict included)."""
        return self._gram_version

    @property
    def width(self) -> int:
        """L', the feature dimension with the bias column."""
        return self._gram_sum.shape[-1]

    @property
    def dtype(self) -> torch.dtype:
        """The statistics' dtype."""
        return self._gram_sum.dtype

    def _gram_changed(self) -> None:
        self._gram_version += 1

    def _load_from_state_dict(self, state_dict, prefix, local_metadata, strict, missing_keys, unexpected_keys,
                              error_msgs) -> None:
        keys = [f"{prefix}held_rows.{k}" for k in range(self.groups)]
        held = [state_dict.pop(key) for key in keys if key in state_dict]
        gram_key = prefix + "gram"
        if held:  # saved while holding: an empty Gram and every group's rows
            shapes = [tuple(r.shape) for r in held]
            if len(held) != self.groups or any(len(sh) != 2 or sh[1] != self.width for sh in shapes):
                error_msgs.append(f"{prefix}held_rows: expected {self.groups} tensors of shape (N, {self.width}), "
                                  f"got shapes {shapes}")
                return
            if gram_key in state_dict and state_dict[gram_key].numel():
                error_msgs.append(f"{gram_key}: expected an empty Gram beside held rows, "
                                  f"got shape {tuple(state_dict[gram_key].shape)}")
                return
            state_dict.pop(gram_key, None)
        fresh_zeros = self._held is not None  # holding: the Gram buffer is zeros already
        self._held = None  # a loaded Gram holds every row
        super()._load_from_state_dict(state_dict, prefix, local_metadata, strict, missing_keys, unexpected_keys,
                                      error_msgs)
        if held:
            missing_keys[:] = [key for key in missing_keys if key != gram_key]
            if not fresh_zeros:
                self._gram_sum.zero_()
            self._held = [[r.to(self._gram_sum)] for r in held]
            if not self.hold_rows or max(r.shape[0] for r in held) > self.hold_rows:
                self._form_held_gram()
        self._gram_changed()

    # ------------------------------------------------------------------ validation
    def _check_rows(
        self, features: Tensor, targets: Tensor | None, index: Tensor | None, weight: Tensor | None,
        *, finite_features: bool = True,
    ) -> tuple[Tensor | None, Tensor | None]:
        """Validates a chunk of rows; returns the index as int64 and the weights in ``dtype``.

        ``finite_features=False`` skips the features' finiteness pass, for rows whose Gram is
        already in (they were checked when added).
        """
        if not isinstance(features, Tensor) or not features.is_floating_point():
            raise TypeError(f"features must be a floating point tensor, got {_describe(features)}")
        if features.ndim != 2 or features.shape[1] != self.in_features:
            raise ValueError(f"features must have shape (N, {self.in_features}), got {tuple(features.shape)}")
        n = features.shape[0]
        if index is not None:
            if not isinstance(index, Tensor) or index.is_floating_point() or index.dtype == torch.bool:
                raise TypeError(f"index must be an integer tensor, got {_describe(index)}")
            if index.shape != (n,):
                raise ValueError(f"index must have shape ({n},), got {tuple(index.shape)}")
            if n and (index.min() < 0 or index.max() >= self.groups):
                raise ValueError(
                    f"index must lie in [0, {self.groups}), got range [{int(index.min())}, {int(index.max())}]"
                )
        if targets is not None:
            if not isinstance(targets, Tensor) or not targets.is_floating_point():
                raise TypeError(f"targets must be a floating point tensor, got {_describe(targets)}")
            expected = (n, self.outputs * (1 if index is not None else self.groups))
            if tuple(targets.shape) != expected:
                raise ValueError(f"targets must have shape {expected}, got {tuple(targets.shape)}")
        if finite_features:
            _check_finite("features", features)
        if targets is not None:
            _check_finite("targets", targets)
        if index is not None:
            index = index.long()
        if weight is None:
            return index, None
        if not isinstance(weight, Tensor) or weight.shape != (n,):
            raise ValueError(f"weight must be a tensor of shape ({n},), got {_describe(weight)}")
        _check_finite("weights", weight)
        if (weight < 0).any():
            raise ValueError(f"weights must be non-negative, got minimum {float(weight.min())!r}")
        return index, weight.to(self.dtype)

    # ------------------------------------------------------------------ adding and removing rows
    def add_rows_(
        self,
        features: Tensor,
        targets: Tensor | None = None,
        *,
        index: Tensor | None = None,
        weight: Tensor | None = None,
    ) -> NormalEquations:
        """Adds rows to the Gram, the group weights and the total weight, and their targets if given.

        Args:
            features: ``(N, L)`` floating point.
            targets: optional ``(N, c)`` with ``index``, ``(N, K·c)`` without.
            index: optional ``(N,)`` integer group of each row; None: every row informs every group.
            weight: optional ``(N,)`` non-negative weights.

        Examples:
            >>> stats = NormalEquations(in_features=1, outputs=2, bias=False)
            >>> stats.add_rows_(torch.tensor([[2.0]]), torch.tensor([[1.0, 3.0]]), weight=torch.tensor([0.25]))
            NormalEquations(in_features=1, groups=1, outputs=2, bias=False)
            >>> stats.gram, stats.rhs, stats.sq_targets
            (tensor([[[1.]]], dtype=torch.float64), tensor([[[0.5000, 1.5000]]], dtype=torch.float64), tensor([2.5000], dtype=torch.float64))
        """
        index, weight = self._check_rows(features, targets, index, weight)
        self._update_gram(features, targets, index, weight, sign=1.0)
        return self

    def remove_rows_(
        self, features: Tensor, *, index: Tensor | None = None, weight: Tensor | None = None
    ) -> NormalEquations:
        """Subtracts rows added by :meth:`add_rows_` from the Gram and the weights (not the targets).

        The same rows, index and weights undo the addition exactly up to rounding. A removal
        that would leave a group with a negative weight (beyond a relative 1e-9) is refused.

        Examples:
            >>> stats = NormalEquations(in_features=1, bias=False)
            >>> rows = torch.tensor([[1.0], [2.0]])
            >>> stats.add_rows_(rows).remove_rows_(rows[:1]).gram
            tensor([[[4.]]], dtype=torch.float64)
            >>> stats.remove_rows_(rows)
            Traceback (most recent call last):
            ...
            ValueError: removing these rows would make group 0's weight negative: it holds 1, the rows weigh 2
        """
        index, weight = self._check_rows(features, None, index, weight)
        self._update_gram(features, None, index, weight, sign=-1.0)
        return self

    def _update_gram(
        self, features: Tensor, targets: Tensor | None, index: Tensor | None, weight: Tensor | None, *, sign: float
    ) -> None:
        n = features.shape[0]
        total = self.total_weight.new_tensor(float(n)) if weight is None else weight.sum()
        if index is None:
            delta = total.expand(self.groups)
            counts = [n] * self.groups
            parts = [(slice(None), None, range(self.groups))]
        else:
            delta = torch.bincount(index, weights=weight, minlength=self.groups).to(self.dtype)
            counts = torch.bincount(index, minlength=self.groups).tolist()
            parts = [(slice(k, k + 1), (index == k).nonzero().squeeze(1), (k,)) for k in index.unique().tolist()]
        hold = self._held is not None and sign > 0 and all(
            sum(map(len, chunks)) + new <= self.hold_rows for chunks, new in zip(self._held, counts, strict=True))
        if not hold:
            self._form_held_gram()
        if sign < 0:
            short = (delta > 0) & (self.group_weight - delta < -_REMOVAL_RTOL * delta)
            if short.any():
                k = int(short.nonzero()[0])
                raise ValueError(
                    f"removing these rows would make group {k}'s weight negative: it holds "
                    f"{float(self.group_weight[k]):.6g}, the rows weigh {float(delta[k]):.6g}"
                )
        if targets is not None:
            t, tw = self._weighted(targets, weight)
            self.sq_targets += self._per_group(tw * t, index).sum(-1)
        for groups, rows, group_ids in parts:
            for start in range(0, n if rows is None else rows.numel(), CHUNK_ROWS):
                sel = slice(start, start + CHUNK_ROWS) if rows is None else rows[start : start + CHUNK_ROWS]
                root = None if weight is None else weight[sel].sqrt()[:, None]
                phi = self._augmented(features[sel], root)
                if hold:
                    for k in group_ids:
                        self._held[k].append(phi)
                elif len(group_ids) == 1:  # in place: no L'×L' temporaries
                    self._gram_sum[group_ids[0]].addmm_(phi.T, phi, alpha=sign)
                else:
                    self._gram_sum.add_(phi.T @ phi, alpha=sign)
                if targets is not None:
                    t_root = t[sel] if root is None else t[sel] * root
                    self.rhs[groups] += (t_root.T @ phi).reshape(-1, self.outputs, self.width).transpose(1, 2)
        self.group_weight.add_(delta, alpha=sign)
        self.total_weight.add_(total, alpha=sign)
        self._gram_changed()

    def _augmented(self, features: Tensor, root: Tensor | None) -> Tensor:
        """``[φ, 1]·√w`` in ``dtype``, written once into a fresh buffer."""
        phi = self._gram_sum.new_empty(features.shape[0], self.width)
        phi[:, : self.in_features] = features
        if self.bias:
            phi[:, self.in_features] = 1.0
        return phi if root is None else phi.mul_(root)

    def add_targets_(
        self,
        features: Tensor,
        targets: Tensor,
        *,
        index: Tensor | None = None,
        weight: Tensor | None = None,
    ) -> NormalEquations:
        """Adds the target statistics ``rhs`` and ``Σ w ‖t‖²`` of rows whose Gram is already in.

        ``Φᵀ(w t)`` is formed in the features' dtype (float32 features stay float32; at least
        float32), ``CHUNK_ROWS`` rows at a time, each chunk summed into ``rhs`` in ``dtype``.
        The arguments are those of :meth:`add_rows_`; the Gram, the weights and
        :attr:`gram_version` are left alone, and the features are not checked for NaN / inf again
        (they were when their rows were added: this runs once per Bellman round over the replay).

        Examples:
            >>> stats = NormalEquations(in_features=1, groups=2)
            >>> rows, index = torch.tensor([[1.0], [2.0]]), torch.tensor([0, 1])
            >>> stats.add_rows_(rows, index=index).add_targets_(rows, torch.ones(2, 1), index=index).rhs[..., 0]
            tensor([[1., 1.],
                    [2., 1.]], dtype=torch.float64)
        """
        index, weight = self._check_rows(features, targets, index, weight, finite_features=False)
        t, tw = self._weighted(targets, weight)
        self.sq_targets += self._per_group(tw * t, index).sum(-1)
        if self.bias:
            self.rhs[:, self.in_features] += self._per_group(tw, index)
        if index is not None:  # each row's targets in its own group's columns, zeros elsewhere
            n = tw.shape[0]
            spread = tw.new_zeros(n, self.groups, self.outputs)
            spread[torch.arange(n, device=index.device), index] = tw
            tw = spread.reshape(n, -1)
        compute = torch.promote_types(features.dtype, torch.float32)
        feature_rows = self.rhs[:, : self.in_features]
        for start in range(0, features.shape[0], CHUNK_ROWS):
            sel = slice(start, start + CHUNK_ROWS)
            # (K·c, N) @ (N, L): for few columns this orientation is many times faster than Φᵀ @ Y.
            product = tw[sel].to(compute).T @ features[sel].to(compute)
            feature_rows += product.to(self.dtype).reshape(self.groups, self.outputs, -1).transpose(1, 2)
        return self

    def _weighted(self, targets: Tensor, weight: Tensor | None) -> tuple[Tensor, Tensor]:
        """``(t, w·t)`` in ``dtype``."""
        t = targets.to(self.dtype)
        return t, (t if weight is None else t * weight[:, None])

    def _per_group(self, values: Tensor, index: Tensor | None) -> Tensor:
        """Sums rows per group: ``(N, K·c)`` without ``index``, ``(N, c)`` with it → ``(K, c)``."""
        if index is None:
            return values.sum(0).reshape(self.groups, -1)
        return values.new_zeros(self.groups, values.shape[1]).index_add_(0, index, values)

    def group_rows(
        self,
        features: Tensor,
        targets: Tensor,
        *,
        index: Tensor | None = None,
        weight: Tensor | None = None,
    ) -> list[tuple[Tensor, Tensor]]:
        """Each group's rows as :meth:`add_rows_` would add them: ``(√w [φ, 1], √w t)`` in ``dtype``.

        For statistics that need the rows themselves (exact leave-one-out). The arguments are
        those of :meth:`add_rows_`.

        Examples:
            >>> stats = NormalEquations(in_features=1, groups=2)
            >>> stats.group_rows(torch.tensor([[2.0], [3.0]]), torch.ones(2, 1), index=torch.tensor([1, 1]))[1][0]
            tensor([[2., 1.],
                    [3., 1.]], dtype=torch.float64)
        """
        index, weight = self._check_rows(features, targets, index, weight)
        root = None if weight is None else weight.sqrt()
        phi = self._augmented(features, None if root is None else root[:, None])
        t = self._weighted(targets, root)[1]
        if index is None:
            return [(phi, t[:, k * self.outputs : (k + 1) * self.outputs]) for k in range(self.groups)]
        return [(phi[index == k], t[index == k]) for k in range(self.groups)]

    # ------------------------------------------------------------------ whole-statistics updates
    def reset_(self) -> NormalEquations:
        """Zeroes every statistic.

        Examples:
            >>> NormalEquations(in_features=1).add_rows_(torch.ones(3, 1)).reset_().total_weight
            tensor(0., dtype=torch.float64)
        """
        for name in self.BUFFERS:
            self._buffers[name].zero_()
        self._start_holding()
        self._gram_changed()
        return self

    def reset_targets_(self) -> NormalEquations:
        """Zeroes ``rhs`` and ``sq_targets``, keeping the Gram (and :attr:`gram_version`).

        Examples:
            >>> stats = NormalEquations(in_features=1, bias=False).add_rows_(torch.ones(2, 1), torch.ones(2, 1))
            >>> stats.reset_targets_().rhs.sum(), stats.gram.sum()
            (tensor(0., dtype=torch.float64), tensor(2., dtype=torch.float64))
        """
        self.rhs.zero_()
        self.sq_targets.zero_()
        return self

    def decay_(self, factor: float) -> NormalEquations:
        """Multiplies every statistic by ``factor`` ∈ (0, 1] (exponential forgetting).

        Examples:
            >>> NormalEquations(in_features=1).add_rows_(torch.ones(4, 1)).decay_(0.5).total_weight
            tensor(2., dtype=torch.float64)
        """
        if not 0 < factor <= 1:
            raise ValueError(f"decay factor must be in (0, 1], got {factor!r}")
        for name in self.BUFFERS:
            self._buffers[name].mul_(factor)
        # Held rows scale by √factor (their Gram by factor); groups may share a row tensor.
        for chunk in {id(c): c for chunks in self._held or [] for c in chunks}.values():
            chunk.mul_(factor**0.5)
        self._gram_changed()
        return self

    def all_reduce_(
        self, group: dist.ProcessGroup | None = None, *, part: Literal["all", "gram", "targets"] = "all"
    ) -> NormalEquations:
        """Sums statistics over ``torch.distributed`` ranks; a no-op when not initialised.

        Args:
            group: the process group (None: the default one).
            part: ``"all"`` every statistic; ``"gram"`` the Gram and the weights
                (:attr:`GRAM_BUFFERS`); ``"targets"`` ``rhs`` and ``sq_targets`` alone, for a
                fitted-Q round whose Gram was summed already.

        Examples:
            >>> NormalEquations(in_features=1).add_rows_(torch.ones(4, 1)).all_reduce_().total_weight
            tensor(4., dtype=torch.float64)
        """
        names = {"all": self.BUFFERS, "gram": self.GRAM_BUFFERS, "targets": self.TARGET_BUFFERS}.get(part)
        if names is None:
            raise ValueError(f"part must be 'all', 'gram' or 'targets', got {part!r}")
        if dist.is_available() and dist.is_initialized():
            with collective(f"all-reduce of the normal equations' {part} statistics"):
                for name in names:
                    dist.all_reduce(getattr(self, name), op=dist.ReduceOp.SUM, group=group)
            if part != "targets":
                self._gram_changed()
        return self

    def extra_repr(self) -> str:
        return f"in_features={self.in_features}, groups={self.groups}, outputs={self.outputs}, bias={self.bias}"


def _describe(x: object) -> str:
    if isinstance(x, Tensor):
        return f"shape {tuple(x.shape)} and dtype {x.dtype}"
    return type(x).__name__
