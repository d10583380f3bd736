"""LstsqHead against a float64 ridge oracle, plus TorchRL plumbing and bad input."""

from __future__ import annotations

import itertools

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from tensordict import TensorDict
from tensordict.nn import TensorDictModule, TensorDictSequential
from torchrl.data import OneHot
from torchrl.modules import QValueActor

from torchrl_elm.modules import LstsqHead
from torchrl_elm.solvers import KernelRidgeFactor, RidgeFactor

f64 = torch.float64


def ridge_oracle(phi, t, *, ridge, weight=None, prior=None, bias=True, bias_ratio=1.0, n=None):
    """Solves min (1/n) Σ w (φβ − t)² + λ Σ d (β − β0)² with lstsq on the stacked system.

    ``n`` defaults to Σ w.
    """
    phi, t = phi.to(f64), t.to(f64).reshape(phi.shape[0], -1)
    if bias:
        phi = torch.cat([phi, torch.ones(phi.shape[0], 1, dtype=f64)], 1)
    w = torch.ones(phi.shape[0], dtype=f64) if weight is None else weight.to(f64)
    n = w.sum() if n is None else n
    width = phi.shape[1]
    d = torch.ones(width, dtype=f64)
    if bias:
        d[-1] = bias_ratio
    prior = torch.zeros(width, t.shape[1], dtype=f64) if prior is None else prior.to(f64)
    root = (w / n).sqrt()[:, None]
    rows = torch.cat([phi * root, torch.diag((ridge * d).sqrt())])
    rhs = torch.cat([t * root, (ridge * d).sqrt()[:, None] * prior])
    return torch.linalg.lstsq(rows, rhs, driver="gelsd").solution


def chunks(n, k):
    edges = torch.linspace(0, n, k + 1).round().long().tolist()
    return [slice(a, b) for a, b in itertools.pairwise(edges)]


def rel_err(a, b):
    return float((a - b).norm() / b.norm().clamp_min(1e-300))


problem = st.fixed_dictionaries(
    {
        "n": st.integers(2, 120),
        "l": st.integers(1, 40),
        "m": st.integers(1, 4),
        "ridge": st.floats(1e-4, 1.0),
        "rank": st.one_of(st.none(), st.integers(1, 5)),
        "weighted": st.booleans(),
        "seed": st.integers(0, 2**16),
    }
)


def make_problem(p):
    g = torch.Generator().manual_seed(p["seed"])
    phi = torch.randn(p["n"], p["l"], generator=g, dtype=f64)
    if p["rank"] is not None and p["rank"] < p["l"]:  # rank-deficient H
        phi = phi[:, : p["rank"]] @ torch.randn(p["rank"], p["l"], generator=g, dtype=f64)
    t = torch.randn(p["n"], p["m"], generator=g, dtype=f64)
    w = torch.rand(p["n"], generator=g, dtype=f64) + 0.1 if p["weighted"] else None
    return phi, t, w


@settings(max_examples=60, deadline=None)
@given(problem)
def test_one_chunk_and_fifty_chunks_match_the_ridge_oracle(p):
    phi, t, w = make_problem(p)
    expected = ridge_oracle(phi, t, ridge=p["ridge"], weight=w)
    for k in (1, min(50, p["n"])):
        head = LstsqHead(in_features=p["l"], out_features=p["m"], ridge=p["ridge"])
        for sl in chunks(p["n"], k):
            head.accumulate(phi[sl], t[sl], weight=None if w is None else w[sl])
        head.solve_()
        assert rel_err(head.beta, expected) < 1e-8


@settings(max_examples=40, deadline=None)
@given(problem, st.integers(0, 3))
def test_per_action_statistics_match_one_oracle_per_action(p, extra_actions):
    phi, t, w = make_problem(p)
    m = p["m"] + extra_actions  # some actions may never be taken
    g = torch.Generator().manual_seed(p["seed"] + 1)
    action = torch.randint(0, m, (p["n"],), generator=g)
    y = t[:, 0]
    prior = torch.randn(p["l"] + 1, m, generator=g, dtype=f64)
    head = LstsqHead(in_features=p["l"], out_features=m, per_output=True, ridge=p["ridge"], prior=True)
    head.beta.copy_(prior)
    for sl in chunks(p["n"], min(7, p["n"])):
        head.accumulate(phi[sl], y[sl], action=action[sl], weight=None if w is None else w[sl])
    head.solve_()
    w_all = torch.ones(p["n"], dtype=f64) if w is None else w
    for a in range(m):
        # Rows of other actions get zero weight but still count in n (rare actions shrink).
        w_a = torch.where(action == a, w_all, torch.zeros_like(w_all))
        expected = ridge_oracle(phi, y, ridge=p["ridge"], weight=w_a, prior=prior[:, a : a + 1], n=w_all.sum())
        assert rel_err(head.beta[:, a : a + 1], expected) < 1e-8


def test_one_hot_actions_equal_index_actions():
    phi, y = torch.randn(30, 5), torch.randn(30)
    action = torch.randint(0, 3, (30,))
    by_index = LstsqHead(in_features=5, out_features=3, per_output=True).accumulate(phi, y, action=action)
    one_hot = torch.nn.functional.one_hot(action, 3).bool()
    by_one_hot = LstsqHead(in_features=5, out_features=3, per_output=True).accumulate(phi, y, action=one_hot)
    assert torch.equal(by_index.solve_().beta, by_one_hot.solve_().beta)


def test_per_output_without_action_equals_shared_head():
    phi, t = torch.randn(40, 6), torch.randn(40, 3)
    shared = LstsqHead(in_features=6, out_features=3).accumulate(phi, t).solve_()
    grouped = LstsqHead(in_features=6, out_features=3, per_output=True).accumulate(phi, t).solve_()
    torch.testing.assert_close(shared.beta, grouped.beta, rtol=1e-10, atol=1e-12)


def test_fewer_samples_than_features_and_zero_bias_ratio_like_small_ridge():
    phi, t = torch.randn(5, 50, dtype=f64), torch.randn(5, 2, dtype=f64)
    head = LstsqHead(in_features=50, out_features=2, ridge=1e-2, bias_ridge_ratio=1e-3)
    head.accumulate(phi, t).solve_()
    expected = ridge_oracle(phi, t, ridge=1e-2, bias_ratio=1e-3)
    assert rel_err(head.beta, expected) < 1e-8


@pytest.mark.parametrize("rank", [3, 8])
def test_pinv_solver_gives_the_minimum_norm_least_squares_solution(rank):
    g = torch.Generator().manual_seed(rank)
    phi = torch.randn(20, rank, generator=g, dtype=f64) @ torch.randn(rank, 8, generator=g, dtype=f64)
    t = torch.randn(20, 2, generator=g, dtype=f64)
    head = LstsqHead(in_features=8, out_features=2, bias=False, solver="pinv", rcond=1e-10)
    head.accumulate(phi, t).solve_()
    torch.testing.assert_close(head.beta, torch.linalg.pinv(phi) @ t, rtol=1e-6, atol=1e-8)


def test_eigh_solver_equals_cholesky():
    phi, t = torch.randn(60, 10, dtype=f64), torch.randn(60, 2, dtype=f64)
    chol = LstsqHead(in_features=10, out_features=2, ridge=1e-3).accumulate(phi, t).solve_()
    eig = LstsqHead(in_features=10, out_features=2, ridge=1e-3, solver="eigh").accumulate(phi, t).solve_()
    torch.testing.assert_close(chol.beta, eig.beta, rtol=1e-9, atol=1e-11)


def test_cholesky_falls_back_when_the_factorisation_fails(caplog):
    # A rank-1 Gram with a ridge far below its round-off is numerically singular.
    phi = torch.ones(10, 4, dtype=f64) * 1e8
    head = LstsqHead(in_features=4, out_features=1, bias=False, ridge=1e-300)
    with caplog.at_level("WARNING"):
        head.accumulate(phi, torch.ones(10, 1, dtype=f64)).solve_()
    assert "Cholesky failed" in caplog.text
    assert torch.isfinite(head.beta).all()
    torch.testing.assert_close(phi @ head.beta, torch.ones(10, 1, dtype=f64), rtol=1e-6, atol=1e-6)


def test_decay_keeps_the_solution_of_uniformly_decayed_data():
    phi, t = torch.randn(50, 4, dtype=f64), torch.randn(50, 1, dtype=f64)
    head = LstsqHead(in_features=4, out_features=1).accumulate(phi, t)
    before = head.solve_().beta.clone()
    head.decay_stats_(0.5)
    torch.testing.assert_close(head.solve_().beta, before)
    head.accumulate(phi[:10], t[:10] + 5.0)  # new data now weighs twice as much as before
    w = torch.cat([torch.full((50,), 0.5, dtype=f64), torch.ones(10, dtype=f64)])
    expected = ridge_oracle(torch.cat([phi, phi[:10]]), torch.cat([t, t[:10] + 5]), ridge=1e-3, weight=w)
    assert rel_err(head.solve_().beta, expected) < 1e-8


def test_same_data_gives_bit_identical_beta_and_state_dict_round_trips():
    phi, t = torch.randn(64, 7), torch.randn(64, 3)
    a = LstsqHead(in_features=7, out_features=3).accumulate(phi, t).solve_()
    b = LstsqHead(in_features=7, out_features=3).accumulate(phi, t).solve_()
    assert torch.equal(a.beta, b.beta)
    c = LstsqHead(in_features=7, out_features=3)
    c.load_state_dict(a.state_dict())
    assert torch.equal(c.predict(phi), a.predict(phi))
    c.accumulate(phi, t).solve_()  # the statistics came along too: twice the same data
    torch.testing.assert_close(c.gram, 2 * a.gram, rtol=1e-14, atol=0)  # added in place: rounding only
    assert list(a.parameters()) == []


def test_predict_accepts_leading_dims_and_keeps_feature_dtype():
    head = LstsqHead(in_features=4, out_features=2).accumulate(torch.randn(20, 4), torch.randn(20, 2)).solve_()
    out = head.predict(torch.randn(3, 5, 4))
    assert out.shape == (3, 5, 2) and out.dtype == torch.float32
    assert head.predict(torch.randn(4)).shape == (2,)


def test_plugs_into_qvalue_actor_unchanged():
    encoder = TensorDictModule(torch.nn.Tanh(), in_keys=["observation"], out_keys=["hidden"])
    head = LstsqHead(in_features=4, out_features=3, per_output=True)
    head.accumulate(torch.randn(30, 4), torch.randn(30), action=torch.randint(0, 3, (30,))).solve_()
    actor = QValueActor(TensorDictSequential(encoder, head), spec=OneHot(3))
    td = actor(TensorDict(observation=torch.randn(5, 4), batch_size=[5]))
    assert td["action"].shape == (5, 3) and td["action_value"].shape == (5, 3)
    assert torch.equal(td["action"].float().argmax(-1), td["action_value"].argmax(-1))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"ridge": 0.0}, "ridge must be a positive"),
        ({"ridge": -1.0}, "ridge must be a positive"),
        ({"ridge": "auto"}, "ridge must be a positive number or 'gcv'"),
        ({"solver": "qr"}, "solver must be one of"),
        ({"in_features": 0}, "in_features must be a positive int"),
        ({"bias_ridge_ratio": 0.0}, "bias_ridge_ratio"),
    ],
)
def test_bad_constructor_arguments(kwargs, match):
    base = {"in_features": 3, "out_features": 2} | kwargs
    with pytest.raises(ValueError, match=match):
        LstsqHead(**base)


def test_bad_accumulate_and_solve_input():
    head = LstsqHead(in_features=3, out_features=2)
    with pytest.raises(ValueError, match="no data"):
        head.solve_()
    with pytest.raises(TypeError, match="floating point"):
        head.accumulate(torch.ones(4, 3, dtype=torch.long), torch.ones(4, 2))
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3\)"):
        head.accumulate(torch.ones(4, 5), torch.ones(4, 2))
    with pytest.raises(ValueError, match=r"targets must have shape \(4, 2\)"):
        head.accumulate(torch.ones(4, 3), torch.ones(4, 3))
    with pytest.raises(ValueError, match="features contain NaN"):
        head.accumulate(torch.tensor([[1.0, float("nan"), 0.0]]), torch.ones(1, 2))
    with pytest.raises(ValueError, match="targets contain NaN or inf"):
        head.accumulate(torch.ones(1, 3), torch.tensor([[1.0, float("inf")]]))
    with pytest.raises(ValueError, match="per_output=True"):
        head.accumulate(torch.ones(2, 3), torch.ones(2), action=torch.zeros(2, dtype=torch.long))
    with pytest.raises(ValueError, match="non-negative"):
        head.accumulate(torch.ones(2, 3), torch.ones(2, 2), weight=torch.tensor([1.0, -1.0]))
    assert float(head.total_weight) == 0  # nothing half-written by the rejected chunks
    head.accumulate(torch.randn(5, 3), torch.randn(5, 2))
    with pytest.raises(ValueError, match="ridge must be a positive"):
        head.solve_(ridge=0.0)
    grouped = LstsqHead(in_features=3, out_features=2, per_output=True)
    with pytest.raises(ValueError, match=r"action indices must lie in \[0, 2\)"):
        grouped.accumulate(torch.ones(2, 3), torch.ones(2), action=torch.tensor([0, 2]))
    with pytest.raises(TypeError, match="integers"):
        grouped.accumulate(torch.ones(2, 3), torch.ones(2), action=torch.tensor([0.0, 1.0]))


@pytest.mark.parametrize("dtype, tol", [(f64, 1e-12), (torch.float32, 1e-5)])
def test_targets_only_reuses_the_gram_and_matches_a_fresh_fit(dtype, tol):
    phi, y1, y2 = torch.randn(80, 6, dtype=dtype), torch.randn(80, dtype=dtype), torch.randn(80, dtype=dtype)
    action = torch.randint(0, 3, (80,))
    head = LstsqHead(in_features=6, out_features=3, per_output=True)
    head.accumulate(phi, y1, action=action).solve_()
    factor = head._factor
    head.reset_targets_().accumulate(phi, y2, action=action, targets_only=True).solve_()
    assert head._factor is factor  # same Gram: the factorisation was reused
    fresh = LstsqHead(in_features=6, out_features=3, per_output=True).accumulate(phi, y2, action=action).solve_()
    # float32 features: Φᵀt is formed in float32, the Gram in float64.
    assert rel_err(head.beta, fresh.beta) < tol
    head.accumulate(phi[:5], y2[:5], action=action[:5]).solve_()
    assert head._factor is not factor  # the Gram changed: refactored


def test_gram_only_rows_then_targets_equal_a_full_accumulate():
    phi, y, w = torch.randn(60, 5, dtype=f64), torch.randn(60, dtype=f64), torch.rand(60, dtype=f64)
    action = torch.randint(0, 3, (60,))
    head = LstsqHead(in_features=5, out_features=3, per_output=True)
    head.add_rows_(phi[:25], action[:25], w[:25]).add_rows_(phi[25:], action[25:], w[25:])
    head.accumulate(phi, y, action=action, weight=w, targets_only=True).solve_()
    full = LstsqHead(in_features=5, out_features=3, per_output=True).accumulate(phi, y, action=action, weight=w)
    for name in ("gram", "rhs", "sq_targets", "group_weight", "total_weight"):
        torch.testing.assert_close(getattr(head, name), getattr(full, name), rtol=1e-12, atol=1e-12)
    assert rel_err(head.beta, full.solve_().beta) < 1e-10


def test_remove_rows_refactors_and_gives_the_fit_of_the_remaining_rows():
    phi, y = torch.randn(90, 6, dtype=f64), torch.randn(90, dtype=f64)
    action = torch.randint(0, 2, (90,))
    head = LstsqHead(in_features=6, out_features=2, per_output=True).accumulate(phi, y, action=action).solve_()
    factor, before = head._factor, head.beta.clone()
    head.remove_rows_(phi[:40], action[:40]).reset_targets_()
    head.accumulate(phi[40:], y[40:], action=action[40:], targets_only=True).solve_()
    assert head._factor is not factor and not torch.allclose(head.beta, before)
    fresh = LstsqHead(in_features=6, out_features=2, per_output=True).accumulate(phi[40:], y[40:], action=action[40:])
    assert rel_err(head.beta, fresh.solve_().beta) < 1e-10


def test_bad_add_and_remove_rows_input():
    head = LstsqHead(in_features=3, out_features=2, per_output=True)
    head.add_rows_(torch.ones(4, 3), torch.tensor([0, 0, 1, 1]))
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3\)"):
        head.add_rows_(torch.ones(4, 2))
    with pytest.raises(ValueError, match=r"action indices must lie in \[0, 2\)"):
        head.remove_rows_(torch.ones(2, 3), torch.tensor([0, 2]))
    with pytest.raises(ValueError, match=r"weight must be a tensor of shape \(2,\)"):
        head.remove_rows_(torch.ones(2, 3), torch.tensor([0, 1]), torch.ones(3))
    with pytest.raises(ValueError, match="features contain NaN"):
        head.remove_rows_(torch.full((1, 3), float("nan")), torch.tensor([0]))
    with pytest.raises(ValueError, match="group 1's weight negative"):
        head.remove_rows_(torch.ones(3, 3), torch.tensor([1, 1, 1]))
    assert head.group_weight.tolist() == [2.0, 2.0]  # the refused removal left nothing behind
    with pytest.raises(ValueError, match="per_output=True"):
        LstsqHead(in_features=3, out_features=2).add_rows_(torch.ones(1, 3), torch.tensor([0]))


def test_state_dict_holds_the_statistics_and_loads_the_flat_layout():
    head = LstsqHead(in_features=3, out_features=2).accumulate(torch.randn(10, 3), torch.randn(10, 2)).solve_()
    state = head.state_dict()
    assert {"beta", "selected_ridge", "stats.gram", "stats.rhs", "stats.total_weight"} <= set(state)
    flat = {k.removeprefix("stats."): v for k, v in state.items()}  # the layout before NormalEquations
    restored = LstsqHead(in_features=3, out_features=2)
    restored.load_state_dict(flat)
    assert torch.equal(restored.gram, head.gram) and torch.equal(restored.solve_().beta, head.beta)


@pytest.mark.parametrize("dtype", [torch.float32, f64])
@pytest.mark.parametrize("bias", [True, False])
def test_predict_equals_the_matrix_product(dtype, bias):
    head = LstsqHead(in_features=5, out_features=4, bias=bias)
    head.beta.copy_(torch.randn_like(head.beta))
    phi = torch.randn(7, 5, dtype=dtype)
    weight = head.beta.to(dtype)
    expected = phi @ weight[:5] + (weight[5] if bias else 0)
    out = head.predict(phi)
    assert out.dtype == dtype
    torch.testing.assert_close(out, expected)


def test_predict_with_an_explicit_beta():
    head = LstsqHead(in_features=2, out_features=1, bias=False)
    assert torch.equal(head.predict(torch.ones(3, 2), beta=torch.tensor([[1.0], [2.0]])), torch.full((3, 1), 3.0))


@pytest.mark.parametrize("per_output, weighted", [(True, False), (True, True), (False, True)])
def test_few_rows_solve_in_kernel_form_to_the_gram_s_beta(per_output, weighted):
    phi = torch.randn(30, 80, dtype=f64)  # ≤ 40 rows per group: held, the kernel form
    action = torch.randint(0, 3, (30,)) if per_output else None
    w = torch.rand(30, dtype=f64) + 0.1 if weighted else None
    targets = torch.randn(*((30,) if per_output else (30, 3)), dtype=f64)
    kernel, gram = (LstsqHead(in_features=80, out_features=3, per_output=per_output, ridge=1e-2,
                              bias_ridge_ratio=0.3, kernel_rows=rows) for rows in (None, 0))
    for head in (kernel, gram):
        head.add_rows_(phi[:10], None if action is None else action[:10], None if w is None else w[:10])
        head.add_rows_(phi[10:], None if action is None else action[10:], None if w is None else w[10:])
        head.accumulate(phi, targets, action=action, weight=w, targets_only=True)
    assert kernel.stats.held_rows() is not None and gram.stats.held_rows() is None
    assert rel_err(kernel.solve_().beta, gram.solve_().beta) < 1e-10
    assert isinstance(kernel._factor[1], KernelRidgeFactor) and isinstance(gram._factor[1], RidgeFactor)
    assert rel_err(kernel.solve_(prior=True).beta, gram.solve_(prior=True).beta) < 1e-10
    assert kernel.stats.held_rows() is not None  # solving never formed the Gram
    torch.testing.assert_close(kernel.gram, gram.gram, rtol=1e-12, atol=1e-12)  # reading it does


def test_a_head_saved_in_kernel_form_resumes_in_kernel_form_to_the_same_beta():
    phi, action, targets = torch.randn(30, 80, dtype=f64), torch.randint(0, 3, (30,)), torch.randn(30, dtype=f64)
    head = LstsqHead(in_features=80, out_features=3, per_output=True, ridge=1e-2)
    head.add_rows_(phi[:20], action[:20])
    state = head.state_dict()  # rows held: no (3, 81, 81) Gram in it
    assert state["stats.gram"].numel() == 0 and head.stats.held_rows() is not None
    resumed = LstsqHead(in_features=80, out_features=3, per_output=True, ridge=1e-2)
    resumed.load_state_dict(state)
    for h in (head, resumed):
        h.add_rows_(phi[20:], action[20:]).accumulate(phi, targets, action=action, targets_only=True)
    assert resumed.stats.held_rows() is not None
    torch.testing.assert_close(resumed.solve_().beta, head.solve_().beta, rtol=1e-12, atol=1e-12)


def test_the_kernel_form_gives_way_to_the_gram_past_its_rows_and_for_other_solvers():
    phi, action = torch.randn(30, 20, dtype=f64), torch.zeros(30, dtype=torch.long)
    head = LstsqHead(in_features=20, out_features=2, per_output=True)
    assert head.stats.hold_rows == 10  # half of the 21 columns with the bias
    head.add_rows_(phi[:10], action[:10])
    assert head.stats.held_rows() is not None
    head.add_rows_(phi[10:], action[10:]).accumulate(phi, torch.randn(30, dtype=f64), action, targets_only=True)
    assert head.stats.held_rows() is None and isinstance(head.solve_()._factor[1], RidgeFactor)
    for kwargs in ({"solver": "eigh"}, {"ridge": "gcv"}):
        assert LstsqHead(in_features=20, out_features=2, **kwargs).stats.hold_rows == 0
    with pytest.raises(ValueError, match="kernel_rows must be None or a non-negative int, got -1"):
        LstsqHead(in_features=20, out_features=2, kernel_rows=-1)
