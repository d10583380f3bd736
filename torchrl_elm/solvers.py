"""Batched closed-form solvers for regularised normal equations (ELM_SPEC §0).

Every solver takes the (already normalised) Gram stack ``G`` of shape ``(K, L, L)``, the
right-hand sides ``B`` of shape ``(K, L, c)`` and a diagonal penalty ``d`` of shape ``(L,)`` and
returns ``X`` of shape ``(K, L, c)`` minimising ``‖H X − T‖² + Σ_j d_j ‖X_j − P_j‖²`` for each of
the K systems, where ``P`` is an optional prior of the same shape as ``X``.
:class:`KernelRidgeFactor` gives the same solution from the rows H instead of their Gram, through
the N×N kernel (the dual form), where there are fewer rows than features.
"""

from __future__ import annotations

import logging
from typing import Literal

import torch
from torch import Tensor

SolverName = Literal["cholesky", "eigh", "pinv"]
SOLVERS: tuple[str, ...] = ("cholesky", "eigh", "pinv")

logger = logging.getLogger(__name__)


def symmetrize(gram: Tensor) -> Tensor:
    """Returns ``(G + Gᵀ) / 2`` over the last two dims."""
    return torch.add(gram, gram.transpose(-1, -2)).mul_(0.5)


class RidgeFactor:
    """Factorisation of ``G + diag(d)`` for a stack of K systems, reusable for many right-hand sides.

    ``"cholesky"`` factors with :func:`torch.linalg.cholesky_ex`; systems whose factorisation
    fails are retried with the penalty times 10 (up to ``max_retries`` times) and then handled by
    eigendecomposition. ``"eigh"`` uses the eigendecomposition with a relative eigenvalue cut-off
    ``rcond``. ``"pinv"`` ignores the penalty and gives the Moore–Penrose solution
    ``P + G⁺ (B − G P)`` (the thesis's β = H⁺T when ``P = 0``), so H is never held whole.

    Fitted-Q iterations change only the right-hand side, so one factor serves them all.

    Args:
        gram: ``(K, L, L)`` symmetric positive semi-definite Gram matrices (``"cholesky"`` reads
            only their lower triangle; the others symmetrise).
        penalty: ``(L,)`` non-negative diagonal ridge.
        solver: one of ``"cholesky"``, ``"eigh"``, ``"pinv"``.
        scale: the system is ``scale·G + diag(d)`` (folded into the one copy the solver makes).
        rcond: relative eigenvalue cut-off of the ``eigh`` and ``pinv`` paths.
        max_retries: ridge increases tried before the ``eigh`` fallback.

    Examples:
        >>> G = torch.eye(3, dtype=torch.float64)[None]
        >>> factor = RidgeFactor(G, torch.ones(3, dtype=torch.float64))
        >>> factor.solve(torch.ones(1, 3, 1, dtype=torch.float64)).flatten()
        tensor([0.5000, 0.5000, 0.5000], dtype=torch.float64)
    """

    def __init__(
        self,
        gram: Tensor,
        penalty: Tensor,
        *,
        solver: SolverName = "cholesky",
        scale: float = 1.0,
        rcond: float = 1e-12,
        max_retries: int = 3,
    ) -> None:
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        self.solver = solver
        self.rcond = rcond
        k = gram.shape[0]
        # Per-system penalty actually used (cholesky retries scale it up).
        self.penalty = penalty.expand(k, -1).clone()
        self.gram: Tensor | None = None
        self.chol: Tensor | None = None
        self.eig_index = torch.arange(k, device=gram.device)
        self.eig: tuple[Tensor, Tensor] | None = None
        if solver == "cholesky":
            # Cholesky and its eigh fallback read only the lower triangle: one scaled copy, no
            # symmetrised one (at L = 4,096 that saves about a third of a solve's seconds).
            system = torch.mul(gram, scale)
            system.diagonal(dim1=-2, dim2=-1).add_(penalty)
            self.eig_index = self._factor_cholesky(system, max_retries)
            if self.eig_index.numel():
                logger.warning("Cholesky failed after %d retries; solving %d system(s) by eigh",
                               max_retries, self.eig_index.numel())
                self.penalty[self.eig_index] = penalty
                self.eig = torch.linalg.eigh(system[self.eig_index])
            return
        gram = symmetrize(gram).mul_(scale)
        if solver == "pinv":
            self.gram = gram
            self.eig = torch.linalg.eigh(gram)
        else:
            self.eig = torch.linalg.eigh(gram + torch.diag_embed(self.penalty))

    def _factor_cholesky(self, system: Tensor, max_retries: int) -> Tensor:
        """Factors every system (its penalty on the diagonal), retrying failures with 10× the
        ridge; returns those still failing."""
        self.chol, info = torch.linalg.cholesky_ex(system)  # the common case: one batched call, no copies
        base = self.penalty.clone()
        pending = (info != 0).nonzero().flatten()
        for attempt in range(max_retries):
            if not pending.numel():
                break
            self.penalty[pending] *= 10.0
            logger.warning("Cholesky failed for %d system(s); retrying with the ridge times %g",
                           pending.numel(), 10.0 ** (attempt + 1))
            raised = torch.diag_embed(self.penalty[pending] - base[pending])
            factor, info = torch.linalg.cholesky_ex(system[pending] + raised)
            ok = info == 0
            self.chol[pending[ok]] = factor[ok]
            pending = pending[~ok]
        return pending

    def _eig_apply(self, rhs: Tensor) -> Tensor:
        evals, evecs = self.eig
        cutoff = self.rcond * evals.abs().amax(dim=-1, keepdim=True).clamp_min(torch.finfo(evals.dtype).tiny)
        inv = torch.where(evals > cutoff, 1.0 / evals, torch.zeros_like(evals))
        return evecs @ (inv.unsqueeze(-1) * (evecs.transpose(-1, -2) @ rhs))

    def solve(self, rhs: Tensor, prior: Tensor | None = None) -> Tensor:
        """Returns ``X`` of shape ``(K, L, c)`` for right-hand sides ``rhs`` and optional prior."""
        if self.solver == "pinv":
            if prior is None:
                return self._eig_apply(rhs)
            return prior + self._eig_apply(rhs - self.gram @ prior)
        if prior is not None:
            rhs = rhs + self.penalty[:, :, None] * prior
        if self.solver == "eigh":
            return self._eig_apply(rhs)
        if not self.eig_index.numel():
            return _cholesky_apply(self.chol, rhs)
        solution = torch.empty_like(rhs)
        done = torch.ones(rhs.shape[0], dtype=torch.bool, device=rhs.device)
        done[self.eig_index] = False
        if done.any():
            solution[done] = _cholesky_apply(self.chol[done], rhs[done])
        solution[self.eig_index] = self._eig_apply(rhs[self.eig_index])
        return solution


class KernelRidgeFactor:
    """:class:`RidgeFactor`'s ``"cholesky"`` solve of ``RᵀR + diag(d)``, from the rows R themselves.

    Where a system has fewer rows N than features L (the first solves of a Q-learner, each action
    having been taken a few hundred times), the Woodbury identity

        (RᵀR + D)⁻¹ = D⁻¹ − D⁻¹Rᵀ (I + R D⁻¹ Rᵀ)⁻¹ R D⁻¹

    trades the L×L factorisation (O(L³)) for one of the N×N kernel ``I + R D⁻¹ Rᵀ`` (O(N²L)):
    the dual form of the regularised ELM (ELM_SPEC §1). The kernel's eigenvalues are ≥ 1, so it
    always factors. Systems with fewer rows are padded with zero rows, which change nothing.
    ``solve`` then applies the inverse to any right-hand side in O(NL), as the Bellman rounds of
    fitted-Q need. The penalty must be positive.

    Args:
        rows: K tensors ``(N_k, L)``, the (weighted, scaled) rows whose Gram is each system's.
        penalty: ``(L,)`` positive diagonal ridge.

    Examples:
        >>> rows = torch.tensor([[1.0, 0.0, 1.0]], dtype=torch.float64)
        >>> d = torch.full((3,), 0.5, dtype=torch.float64)
        >>> rhs = torch.ones(1, 3, 1, dtype=torch.float64)
        >>> KernelRidgeFactor([rows], d).solve(rhs).flatten()
        tensor([0.4000, 2.0000, 0.4000], dtype=torch.float64)
        >>> RidgeFactor((rows.T @ rows)[None], d).solve(rhs).flatten()
        tensor([0.4000, 2.0000, 0.4000], dtype=torch.float64)
    """

    def __init__(self, rows: list[Tensor], penalty: Tensor) -> None:
        if not rows:
            raise ValueError("KernelRidgeFactor needs the rows of at least one system")
        if not bool((penalty > 0).all()):
            raise ValueError(f"the kernel form needs a positive penalty, got minimum {float(penalty.min())!r}")
        width = penalty.shape[0]
        longest = max(r.shape[0] for r in rows)
        self.rows = penalty.new_zeros(len(rows), longest, width)
        for k, r in enumerate(rows):
            self.rows[k, : r.shape[0]] = r
        self.penalty = penalty.expand(len(rows), -1)
        self.scaled_rows = self.rows / penalty  # R D⁻¹
        kernel = self.scaled_rows @ self.rows.mT
        kernel.diagonal(dim1=-2, dim2=-1).add_(1.0)
        self.chol = torch.linalg.cholesky(kernel)

    def solve(self, rhs: Tensor, prior: Tensor | None = None) -> Tensor:
        """Returns ``X`` of shape ``(K, L, c)``, as :meth:`RidgeFactor.solve` would."""
        if prior is not None:
            rhs = rhs + self.penalty[:, :, None] * prior
        scaled = rhs / self.penalty[:, :, None]  # D⁻¹ b
        return scaled - self.scaled_rows.mT @ _cholesky_apply(self.chol, self.rows @ scaled)


def all_finite(x: Tensor) -> bool:
    """``torch.isfinite(x).all()`` by one reduction in the common case: a sum is finite when every
    entry is, unless finite entries overflow it, which the elementwise test then settles.

    Examples:
        >>> all_finite(torch.tensor([1.0, 2.0])), all_finite(torch.tensor([1.0, float("nan")]))
        (True, False)
    """
    return bool(torch.isfinite(x.sum())) or bool(torch.isfinite(x).all())


def _cholesky_apply(chol: Tensor, rhs: Tensor) -> Tensor:
    """``(L Lᵀ)⁻¹ rhs`` by two triangular solves (several times faster than ``cholesky_solve``
    for the few right-hand sides of a Q-head on CPU)."""
    return torch.linalg.solve_triangular(
        chol.mT, torch.linalg.solve_triangular(chol, rhs, upper=False), upper=True
    )


def solve_normal_equations(
    gram: Tensor,
    rhs: Tensor,
    penalty: Tensor,
    *,
    solver: SolverName = "cholesky",
    prior: Tensor | None = None,
    rcond: float = 1e-12,
    max_retries: int = 3,
) -> Tensor:
    """Solves ``(G + diag(d)) X = B + diag(d) P`` for a stack of K systems (see :class:`RidgeFactor`).

    Examples:
        >>> G = torch.eye(3, dtype=torch.float64)[None]
        >>> B = torch.ones(1, 3, 1, dtype=torch.float64)
        >>> solve_normal_equations(G, B, torch.ones(3, dtype=torch.float64)).flatten()
        tensor([0.5000, 0.5000, 0.5000], dtype=torch.float64)
    """
    factor = RidgeFactor(gram, penalty, solver=solver, rcond=rcond, max_retries=max_retries)
    return factor.solve(rhs, prior)
