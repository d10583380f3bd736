"""Batched closed-form solvers for regularised normal equations (ELM_SPEC §0).

Every solver takes the (already normalised) Gram stack ``G`` of shape ``(K, L, L)``, the
right-hand sides ``B`` of shape ``(K, L, c)`` and a diagonal penalty ``d`` of shape ``(L,)`` and
returns ``X`` of shape ``(K, L, c)`` minimising ``‖H X − T‖² + Σ_j d_j ‖X_j − P_j‖²`` for each of
the K systems, where ``P`` is an optional prior of the same shape as ``X``.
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
        gram: ``(K, L, L)`` symmetric positive semi-definite Gram matrices.
        penalty: ``(L,)`` non-negative diagonal ridge.
        solver: one of ``"cholesky"``, ``"eigh"``, ``"pinv"``.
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
        rcond: float = 1e-12,
        max_retries: int = 3,
    ) -> None:
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        self.solver = solver
        self.rcond = rcond
        gram = symmetrize(gram)
        k = gram.shape[0]
        # Per-system penalty actually used (cholesky retries scale it up).
        self.penalty = penalty.expand(k, -1).clone()
        self.gram = gram if solver == "pinv" else None
        self.chol: Tensor | None = None
        self.eig_index = torch.arange(k, device=gram.device)
        self.eig: tuple[Tensor, Tensor] | None = None
        if solver == "cholesky":
            self.eig_index = self._factor_cholesky(gram, max_retries)
            if self.eig_index.numel():
                logger.warning("Cholesky failed after %d retries; solving %d system(s) by eigh",
                               max_retries, self.eig_index.numel())
                self.penalty[self.eig_index] = penalty
        if self.eig_index.numel():
            target = gram[self.eig_index]
            if solver != "pinv":
                target = target + torch.diag_embed(self.penalty[self.eig_index])
            self.eig = torch.linalg.eigh(target)

    def _factor_cholesky(self, gram: Tensor, max_retries: int) -> Tensor:
        """Factors every system, retrying failures with 10× the ridge; returns those still failing."""
        system = gram.clone()
        system.diagonal(dim1=-2, dim2=-1).add_(self.penalty)
        self.chol, info = torch.linalg.cholesky_ex(system)  # the common case: one batched call, no copies
        pending = (info != 0).nonzero().flatten()
        for attempt in range(max_retries):
            if not pending.numel():
                break
            self.penalty[pending] *= 10.0
            logger.warning("Cholesky failed for %d system(s); retrying with the ridge times %g",
                           pending.numel(), 10.0 ** (attempt + 1))
            factor, info = torch.linalg.cholesky_ex(gram[pending] + torch.diag_embed(self.penalty[pending]))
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
