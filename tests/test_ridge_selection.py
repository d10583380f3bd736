"""GCV and exact LOO ridge selection against brute-force computations."""

from __future__ import annotations

import pytest
import torch

from torchrl_elm.modules import LstsqHead

f64 = torch.float64


def augmented(phi):
    return torch.cat([phi, torch.ones(phi.shape[0], 1, dtype=f64)], 1)


def brute_force_scores(phi, t, mus, prior=None):
    """Returns (gcv, loo) SSE estimates by explicit hat matrices and n refits."""
    x = augmented(phi)
    n, width = x.shape
    prior = torch.zeros(width, t.shape[1], dtype=f64) if prior is None else prior
    gcv, loo = [], []
    for mu in mus:
        m = x.T @ x + mu * torch.eye(width, dtype=f64)
        beta = torch.linalg.solve(m, x.T @ t + mu * prior)
        hat = x @ torch.linalg.solve(m, x.T)
        rss = ((t - x @ beta) ** 2).sum()
        gcv.append(rss / (1 - torch.trace(hat) / n) ** 2)
        total = 0.0
        for i in range(n):
            keep = torch.arange(n) != i
            b = torch.linalg.solve(x[keep].T @ x[keep] + mu * torch.eye(width, dtype=f64), x[keep].T @ t[keep] + mu * prior)
            total += float(((t[i] - x[i] @ b) ** 2).sum())
        loo.append(total)
    return torch.stack(gcv), torch.tensor(loo, dtype=f64)


@pytest.mark.parametrize("use_prior", [False, True])
def test_gcv_and_loo_scores_match_brute_force(use_prior):
    from torchrl_elm import ridge_selection as rs

    g = torch.Generator().manual_seed(0)
    phi = torch.randn(25, 6, generator=g, dtype=f64)
    t = phi @ torch.randn(6, 2, generator=g, dtype=f64) + 0.3 * torch.randn(25, 2, generator=g, dtype=f64)
    head = LstsqHead(in_features=6, out_features=2).accumulate(phi, t)
    if use_prior:
        head.beta.copy_(torch.randn(7, 2, generator=g, dtype=f64))
    grid = [1e-3, 1e-2, 1e-1, 1.0]
    mus = torch.tensor(grid, dtype=f64) * 25
    spec = rs.spectrum(head.gram, head.rhs, head.sq_targets, head.group_weight, head._penalty_shape(),
                       head._prior_stack() if use_prior else None)
    gcv, loo = brute_force_scores(phi, t, mus, head.beta.clone() if use_prior else None)
    torch.testing.assert_close(rs.gcv_scores(spec, mus), gcv, rtol=1e-9, atol=0)
    torch.testing.assert_close(rs.loo_scores(spec, mus, head._group_rows(phi, t, None, None)), loo, rtol=1e-9, atol=0)


def test_selection_prefers_a_large_ridge_for_pure_noise_and_a_small_one_for_clean_data():
    g = torch.Generator().manual_seed(1)
    phi = torch.randn(200, 30, generator=g, dtype=f64)
    clean = phi @ torch.randn(30, 1, generator=g, dtype=f64)
    noise = torch.randn(200, 1, generator=g, dtype=f64)
    grid = [1e-6, 1e-4, 1e-2, 1.0, 100.0]
    for method in ("gcv", "loo"):
        for target, expected in ((clean, 1e-6), (noise, 100.0)):
            head = LstsqHead(in_features=30, out_features=1).accumulate(phi, target)
            kwargs = {"data": [(phi[:120], target[:120]), (phi[120:], target[120:])]} if method == "loo" else {}
            assert head.select_ridge_(grid, method=method, **kwargs) == expected


def test_gcv_ridge_in_solve_and_per_action_groups():
    g = torch.Generator().manual_seed(2)
    phi = torch.randn(300, 10, generator=g, dtype=f64)
    action = torch.randint(0, 3, (300,), generator=g)
    y = torch.randn(300, generator=g, dtype=f64)  # pure noise: heavy ridge wins
    head = LstsqHead(in_features=10, out_features=3, per_output=True, ridge="gcv", ridge_grid=[1e-5, 10.0])
    head.accumulate(phi, y, action=action).solve_()
    assert float(head.selected_ridge) == 10.0
    loo = head.select_ridge_(method="loo", data=[(phi, y, action, None)])
    assert loo == 10.0


def test_ridge_selection_errors():
    head = LstsqHead(in_features=3, out_features=1)
    with pytest.raises(ValueError, match="no data"):
        head.select_ridge_()
    head.accumulate(torch.randn(10, 3), torch.randn(10, 1))
    with pytest.raises(ValueError, match="needs data="):
        head.select_ridge_(method="loo")
    with pytest.raises(ValueError, match="method must be"):
        head.select_ridge_(method="kfold")
    with pytest.raises(ValueError, match="ridge grid must be"):
        head.select_ridge_([0.0, 1.0])
