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
    return 0.5 * (gram + gram.transpose(-1, -2))


def _eigh_solve(matrix: Tensor, rhs: Tensor, rcond: float) -> Tensor:
    """Solves ``M X = rhs`` for symmetric ``M`` by eigendecomposition, dropping tiny eigenvalues."""
    evals, evecs = torch.linalg.eigh(matrix)
    cutoff = rcond * evals.abs().amax(dim=-1, keepdim=True).clamp_min(torch.finfo(evals.dtype).tiny)
    inv = torch.where(evals > cutoff, 1.0 / evals, torch.zeros_like(evals))
    return evecs @ (inv.unsqueeze(-1) * (evecs.transpose(-1, -2) @ rhs))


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
    """Solves ``(G + diag(d)) X = B + diag(d) P`` for a stack of K systems.

    ``"cholesky"`` factors ``G + diag(d)`` with :func:`torch.linalg.cholesky_ex`; systems whose
    factorisation fails are retried with the penalty times 10 (up to ``max_retries`` times) and
    then solved by ``"eigh"``. ``"eigh"`` solves by eigendecomposition with a relative eigenvalue
    cut-off ``rcond``. ``"pinv"`` ignores the penalty and returns the Moore–Penrose solution
    ``P + G⁺ (B − G P)`` (the thesis's β = H⁺T when ``P = 0``), so H is never held whole.

    Args:
        gram: ``(K, L, L)`` symmetric positive semi-definite Gram matrices.
        rhs: ``(K, L, c)`` right-hand sides ``Hᵀ T``.
        penalty: ``(L,)`` non-negative diagonal ridge.
        solver: one of ``"cholesky"``, ``"eigh"``, ``"pinv"``.
        prior: optional ``(K, L, c)`` solution to shrink towards.
        rcond: relative eigenvalue cut-off of the ``eigh`` and ``pinv`` paths.
        max_retries: ridge increases tried before the ``eigh`` fallback.

    Examples:
        >>> G = torch.eye(3, dtype=torch.float64)[None]
        >>> B = torch.ones(1, 3, 1, dtype=torch.float64)
        >>> solve_normal_equations(G, B, torch.ones(3, dtype=torch.float64)).flatten()
        tensor([0.5000, 0.5000, 0.5000], dtype=torch.float64)
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    gram = symmetrize(gram)
    if solver == "pinv":
        if prior is None:
            return _eigh_solve(gram, rhs, rcond)
        return prior + _eigh_solve(gram, rhs - gram @ prior, rcond)
    penalized_rhs = rhs if prior is None else rhs + penalty[:, None] * prior
    if solver == "eigh":
        return _eigh_solve(gram + torch.diag_embed(penalty), penalized_rhs, rcond)

    solution = torch.empty_like(rhs)
    pending = torch.arange(gram.shape[0], device=gram.device)
    scale = 1.0
    for _attempt in range(max_retries + 1):
        diag = torch.diag_embed(penalty * scale)
        sub_rhs = rhs[pending] if prior is None else rhs[pending] + (penalty * scale)[:, None] * prior[pending]
        factor, info = torch.linalg.cholesky_ex(gram[pending] + diag)
        ok = info == 0
        if ok.any():
            solution[pending[ok]] = torch.cholesky_solve(sub_rhs[ok], factor[ok])
        pending = pending[~ok]
        if pending.numel() == 0:
            return solution
        scale *= 10.0
        logger.warning(
            "Cholesky failed for %d system(s); retrying with the ridge times %g", pending.numel(), scale
        )
    logger.warning("Cholesky failed after %d retries; solving %d system(s) by eigh", max_retries, pending.numel())
    solution[pending] = _eigh_solve(gram[pending] + torch.diag_embed(penalty), penalized_rhs[pending], rcond)
    return solution
