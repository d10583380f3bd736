"""RidgeFactor: every solver path against torch.linalg, including the Cholesky → eigh fallback; KernelRidgeFactor against it."""

from __future__ import annotations

import logging

import pytest
import torch

from torchrl_elm.solvers import KernelRidgeFactor, RidgeFactor, all_finite, solve_normal_equations

f64 = torch.float64


def spd_stack(k=3, n=8, seed=0):
    g = torch.Generator().manual_seed(seed)
    a = torch.randn(k, n, n, generator=g, dtype=f64)
    return a @ a.mT / n, torch.randn(k, n, 2, generator=g, dtype=f64)


@pytest.mark.parametrize("solver", ["cholesky", "eigh"])
def test_ridge_solution_matches_a_dense_solve(solver):
    gram, rhs = spd_stack()
    penalty = torch.full((8,), 0.1, dtype=f64)
    expected = torch.linalg.solve(gram + torch.diag(penalty), rhs)
    torch.testing.assert_close(RidgeFactor(gram, penalty, solver=solver).solve(rhs), expected)


def test_prior_pulls_toward_itself_and_factor_serves_many_right_hand_sides():
    gram, rhs = spd_stack()
    penalty = torch.full((8,), 0.5, dtype=f64)
    prior = torch.randn(3, 8, 2, dtype=f64)
    factor = RidgeFactor(gram, penalty)
    expected = torch.linalg.solve(gram + torch.diag(penalty), rhs + penalty[:, None] * prior)
    torch.testing.assert_close(factor.solve(rhs, prior=prior), expected)
    torch.testing.assert_close(factor.solve(2 * rhs), 2 * factor.solve(rhs))


def test_pinv_ignores_the_penalty():
    gram, rhs = spd_stack()
    out = solve_normal_equations(gram, rhs, torch.full((8,), 10.0, dtype=f64), solver="pinv")
    torch.testing.assert_close(out, torch.linalg.pinv(gram) @ rhs)


def test_a_system_cholesky_cannot_factor_falls_back_to_eigh_alone(caplog):
    gram, rhs = spd_stack()
    gram[1] = -torch.eye(8, dtype=f64)  # indefinite even after 3 ridge increases (1e-3 → 1)
    penalty = torch.full((8,), 1e-4, dtype=f64)
    with caplog.at_level(logging.WARNING, logger="torchrl_elm.solvers"):
        out = RidgeFactor(gram, penalty).solve(rhs)
    assert "solving 1 system(s) by eigh" in caplog.text
    good = [0, 2]
    torch.testing.assert_close(out[good], torch.linalg.solve(gram[good] + torch.diag(penalty), rhs[good]))
    # eigh keeps only eigenvalues above the cut-off: none of -I + 1e-4 I, so the solution is 0
    torch.testing.assert_close(out[1], torch.zeros(8, 2, dtype=f64))


@pytest.mark.parametrize("solver", ["cholesky", "eigh", "pinv"])
def test_scale_solves_the_scaled_system(solver):
    gram, rhs = spd_stack()
    penalty = torch.full((8,), 0.1, dtype=f64)
    expected = RidgeFactor(gram / 7.0, penalty, solver=solver).solve(rhs)
    torch.testing.assert_close(RidgeFactor(gram, penalty, solver=solver, scale=1 / 7.0).solve(rhs), expected)


def test_cholesky_reads_only_the_lower_triangle():
    gram, rhs = spd_stack()
    penalty = torch.full((8,), 0.1, dtype=f64)
    garbage = gram.tril() + torch.full_like(gram, 99.0).triu(1)
    torch.testing.assert_close(RidgeFactor(garbage, penalty).solve(rhs), torch.linalg.solve(gram + torch.diag(penalty), rhs))


def test_a_system_that_factors_with_a_larger_ridge_is_solved_with_that_ridge(caplog):
    gram, rhs = spd_stack()
    gram[1] = torch.diag(torch.tensor([-5e-3] + [1.0] * 7, dtype=f64))  # factors once the ridge reaches 1e-2
    penalty = torch.full((8,), 1e-4, dtype=f64)
    with caplog.at_level(logging.WARNING, logger="torchrl_elm.solvers"):
        factor = RidgeFactor(gram, penalty)
    assert "retrying with the ridge times 100" in caplog.text and "by eigh" not in caplog.text
    torch.testing.assert_close(factor.penalty[1], torch.full((8,), 1e-2, dtype=f64))
    raised = torch.linalg.solve(gram[1] + 1e-2 * torch.eye(8, dtype=f64), rhs[1])
    torch.testing.assert_close(factor.solve(rhs)[1], raised)
    torch.testing.assert_close(factor.solve(rhs)[0], torch.linalg.solve(gram[0] + torch.diag(penalty), rhs[0]))


def test_all_finite_sees_nan_and_inf_and_is_not_fooled_by_a_sum_that_overflows():
    assert all_finite(torch.ones(3, dtype=f64))
    assert not all_finite(torch.tensor([1.0, float("nan")], dtype=f64))
    assert not all_finite(torch.tensor([float("inf"), -float("inf")], dtype=f64))
    assert all_finite(torch.full((4,), 1e308, dtype=f64))  # the sum overflows, every entry is finite


@pytest.mark.parametrize("with_prior", [False, True])
def test_kernel_form_equals_the_gram_factor_for_systems_of_unequal_row_counts(with_prior):
    g = torch.Generator().manual_seed(3)
    rows = [torch.randn(n, 12, generator=g, dtype=f64) for n in (2, 5, 0)]  # one system without rows
    penalty = torch.rand(12, generator=g, dtype=f64) + 0.05
    rhs = torch.randn(3, 12, 2, generator=g, dtype=f64)
    prior = torch.randn(3, 12, 2, generator=g, dtype=f64) if with_prior else None
    gram = torch.stack([r.T @ r for r in rows])
    expected = RidgeFactor(gram, penalty).solve(rhs, prior)
    torch.testing.assert_close(KernelRidgeFactor(rows, penalty).solve(rhs, prior), expected, rtol=1e-10, atol=1e-12)


def test_kernel_form_refuses_a_penalty_it_cannot_invert_and_no_systems():
    rows = [torch.ones(2, 3, dtype=f64)]
    with pytest.raises(ValueError, match="positive penalty, got minimum 0.0"):
        KernelRidgeFactor(rows, torch.tensor([1.0, 0.0, 1.0], dtype=f64))
    with pytest.raises(ValueError, match="at least one system"):
        KernelRidgeFactor([], torch.ones(3, dtype=f64))
