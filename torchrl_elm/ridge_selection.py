"""Closed-form ridge selection by GCV or exact leave-one-out from one eigendecomposition.

For ridge regression ``β(λ) = (G + nλD)⁻¹ B`` every candidate λ costs O(L·c) (GCV) or
O(N·L·c) (LOO) once ``G`` is factored, so a whole grid is as cheap as a single solve.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import torch
from torch import Tensor

RidgeSelection = Literal["gcv", "loo"]
DEFAULT_RIDGE_GRID: tuple[float, ...] = tuple(10.0**e for e in torch.arange(-10.0, 2.5, 0.5).tolist())


@dataclass
class Spectrum:
    """Eigendecomposition of the rescaled Gram stack plus what GCV/LOO need from the stats."""

    evals: Tensor  # (K, L), eigenvalues of D^-1/2 G D^-1/2, clamped at 0
    evecs: Tensor  # (K, L, L)
    proj: Tensor  # (K, L, c), Vᵀ D^-1/2 (B − G β0)
    residual_sq: Tensor  # (K,), Σ w ‖t − h β0‖² per group
    group_weight: Tensor  # (K,), Σ w per group
    inv_sqrt_penalty: Tensor  # (L,), D^-1/2
    prior: Tensor | None  # (K, L, c)


def spectrum(
    gram: Tensor,
    rhs: Tensor,
    sq_targets: Tensor,
    group_weight: Tensor,
    penalty_shape: Tensor,
    prior: Tensor | None = None,
) -> Spectrum:
    """Factors the raw (un-normalised) statistics once for a ridge sweep."""
    if prior is not None:
        g_prior = gram @ prior
        sq_targets = sq_targets - 2 * (prior * rhs).sum((-1, -2)) + (prior * g_prior).sum((-1, -2))
        rhs = rhs - g_prior
    inv_sqrt = penalty_shape.rsqrt()
    scaled = inv_sqrt[:, None] * gram * inv_sqrt[None, :]
    evals, evecs = torch.linalg.eigh(0.5 * (scaled + scaled.transpose(-1, -2)))
    proj = evecs.transpose(-1, -2) @ (inv_sqrt[:, None] * rhs)
    return Spectrum(evals.clamp_min(0), evecs, proj, sq_targets, group_weight, inv_sqrt, prior)


def gcv_scores(spec: Spectrum, mus: Tensor) -> Tensor:
    """Generalised cross-validation estimate of the leave-one-out SSE for each shift ``μ = nλ``."""
    denom = spec.evals[None] + mus[:, None, None]  # (R, K, L)
    c2 = (spec.proj**2).sum(-1)[None]  # (1, K, L)
    rss = spec.residual_sq[None] - 2 * (c2 / denom).sum(-1) + (c2 * spec.evals[None] / denom**2).sum(-1)
    dof = (spec.evals[None] / denom).sum(-1)
    n = spec.group_weight[None]
    score = rss.clamp_min(0) / (1 - dof / n.clamp_min(1e-300)) ** 2
    score = torch.where((n > dof) & (n > 0), score, torch.where(n > 0, torch.inf, 0.0))
    return score.sum(-1)


def loo_scores(spec: Spectrum, mus: Tensor, rows: Sequence[tuple[Tensor, Tensor]]) -> Tensor:
    """Exact leave-one-out SSE for each ``μ``; ``rows[k]`` holds group k's weighted ``(H, T)``."""
    scores = torch.zeros(mus.shape[0], dtype=spec.evals.dtype, device=spec.evals.device)
    for k, (h, t) in enumerate(rows):
        if h.shape[0] == 0:
            continue
        base = t if spec.prior is None else t - h @ spec.prior[k]
        p = (h * spec.inv_sqrt_penalty) @ spec.evecs[k]  # (N, L)
        for r, mu in enumerate(mus):
            inv = 1.0 / (spec.evals[k] + mu)
            leverage = (p**2 * inv).sum(-1)
            resid = base - p @ (inv[:, None] * spec.proj[k])
            scores[r] += ((resid / (1 - leverage).clamp_min(1e-12)[:, None]) ** 2).sum()
    return scores


def select_ridge(scores: Tensor, grid: Sequence[float]) -> float:
    """Returns the grid value with the smallest finite score."""
    if not torch.isfinite(scores).any():
        raise ValueError(
            "ridge selection found no grid value with a finite score: too few samples for the "
            f"number of features (grid {list(grid)})"
        )
    return float(grid[int(torch.nan_to_num(scores, nan=torch.inf).argmin())])


def validate_grid(grid: Sequence[float]) -> tuple[float, ...]:
    """Checks that a ridge grid is a non-empty sequence of positive finite numbers."""
    values = tuple(float(g) for g in grid)
    if not values or not all(g > 0 and g < float("inf") for g in values):
        raise ValueError(f"ridge grid must be non-empty positive finite numbers, got {list(grid)!r}")
    return values
