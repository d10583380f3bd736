"""FISTA for the H-ELM sparse autoencoder, run on Gram matrices only (ELM_SPEC section 3.1)."""

from __future__ import annotations

from typing import Literal

import torch
from torch import Tensor

FistaVariant = Literal["reference", "textbook"]
FISTA_VARIANTS = ("reference", "textbook")


def fista_lasso(
    zz: Tensor,
    zx: Tensor,
    *,
    l1_penalty: float,
    iterations: int,
    variant: FistaVariant = "textbook",
) -> Tensor:
    """Approximately solves ``min_D 1/2 ||Z D - X||_F^2 + l1_penalty * ||D||_1`` from Grams.

    Only the sufficient statistics ``Z^T Z`` and ``Z^T X`` are needed, so the data can be
    streamed. ``Lf`` is the largest eigenvalue of ``zz`` (the Lipschitz constant of the gradient
    ``Z^T Z D - Z^T X``).

    * ``"reference"``: the H-ELM authors' MATLAB loop verbatim -- gradient step ``2 / Lf``,
      threshold ``l1_penalty / Lf`` and the extrapolation ``Y = D1 + (t - 1) / t1 * (D - D1)``
      (the reversed sign, which damps rather than accelerates).
    * ``"textbook"``: Beck--Teboulle FISTA -- step ``1 / Lf``, threshold ``l1_penalty / Lf``,
      extrapolation ``Y = D1 + (t - 1) / t1 * (D1 - D)``.

    Args:
        zz: ``(h, h)`` Gram matrix ``Z^T Z``.
        zx: ``(h, d)`` cross term ``Z^T X``.
        l1_penalty: the weight ``lambda`` of the l1 term.
        iterations: number of iterations.
        variant: ``"reference"`` or ``"textbook"``.

    Returns:
        ``D`` of shape ``(h, d)`` in the dtype of ``zz``.

    Examples:
        >>> z = torch.randn(50, 4, dtype=torch.float64)
        >>> x = z @ torch.randn(4, 3, dtype=torch.float64)
        >>> d = fista_lasso(z.T @ z, z.T @ x, l1_penalty=1e-3, iterations=200)
        >>> d.shape
        torch.Size([4, 3])
    """
    if variant not in FISTA_VARIANTS:
        raise ValueError(f"unknown fista_variant {variant!r}; expected one of {FISTA_VARIANTS}")
    lf = torch.linalg.eigvalsh(zz)[-1].clamp_min(torch.finfo(zz.dtype).tiny)
    step = (2.0 if variant == "reference" else 1.0) / lf
    thresh = l1_penalty / lf
    d = torch.zeros_like(zx)
    y = torch.zeros_like(zx)
    t = 1.0
    for _ in range(iterations):
        cm = y - step * (zz @ y - zx)
        d1 = torch.sign(cm) * (cm.abs() - thresh).clamp_min(0)
        t1 = (1.0 + (1.0 + 4.0 * t * t) ** 0.5) / 2.0
        if variant == "reference":
            y = d1 + ((t - 1.0) / t1) * (d - d1)
        else:
            y = d1 + ((t - 1.0) / t1) * (d1 - d)
        t = t1
        d = d1
    return d
