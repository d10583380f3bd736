"""NormalEquations: rows in and out of a replay-sized window equal statistics rebuilt from scratch."""

from __future__ import annotations

import pytest
import torch

from torchrl_elm.modules import LstsqHead, NormalEquations
from torchrl_elm.modules.normal_equations import CHUNK_ROWS

f64 = torch.float64


def rel_err(a, b):
    return float((a - b).norm() / b.norm().clamp_min(1e-300))


def ring_buffer_run(*, weighted, dtype, capacity=240, actions=3, width=12, seed=0):
    """Streams batches through a FIFO of ``capacity`` rows, evicting the oldest rows (batches
    split where needed) for several cycles; returns the incrementally kept head and the rows left."""
    g = torch.Generator().manual_seed(seed)
    head = LstsqHead(in_features=width, out_features=actions, per_output=True, ridge=1e-3)
    rows: list[tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]] = []  # FIFO, oldest first
    held = 0
    for step in range(40):  # ~4.5 cycles of the whole buffer
        n = int(torch.randint(5, 45, (1,), generator=g))
        scale = 10.0 if step < 5 else 1.0  # early, large rows stress the cancellation on removal
        phi = (scale * (torch.randn(n, width, generator=g) + 1.0)).to(dtype)
        action = torch.randint(0, actions, (n,), generator=g)
        w = torch.rand(n, generator=g, dtype=f64) + 0.1 if weighted else None
        head.add_rows_(phi, action, w)
        rows.append((phi, action, w))
        held += n
        while held > capacity:
            phi_old, a_old, w_old = rows[0]
            k = min(held - capacity, phi_old.shape[0])
            head.remove_rows_(phi_old[:k], a_old[:k], None if w_old is None else w_old[:k])
            if k == phi_old.shape[0]:
                rows.pop(0)
            else:
                rows[0] = (phi_old[k:], a_old[k:], None if w_old is None else w_old[k:])
            held -= k
    phi = torch.cat([r[0] for r in rows])
    action = torch.cat([r[1] for r in rows])
    w = torch.cat([r[2] for r in rows]) if weighted else None
    assert phi.shape[0] == capacity
    return head, phi, action, w


@pytest.mark.parametrize("dtype", [torch.float32, f64])
@pytest.mark.parametrize("weighted", [False, True])
def test_ring_buffer_evictions_equal_statistics_rebuilt_from_the_survivors(weighted, dtype):
    head, phi, action, w = ring_buffer_run(weighted=weighted, dtype=dtype)
    rebuilt = LstsqHead(in_features=phi.shape[1], out_features=3, per_output=True, ridge=1e-3)
    rebuilt.add_rows_(phi, action, w)
    for name in ("gram", "group_weight", "total_weight"):
        assert rel_err(getattr(head, name), getattr(rebuilt, name)) < 1e-10, name
    y = torch.randn(phi.shape[0], dtype=dtype, generator=torch.Generator().manual_seed(1))
    for h in (head, rebuilt):  # a Bellman iteration: targets over the rows the replay holds
        h.reset_targets_().accumulate(phi, y, action=action, weight=w, targets_only=True).solve_()
    assert rel_err(head.beta, rebuilt.beta) < 1e-6
    fresh = LstsqHead(in_features=phi.shape[1], out_features=3, per_output=True, ridge=1e-3)
    fresh.accumulate(phi, y, action=action, weight=w).solve_()  # everything from scratch, in float64
    assert rel_err(head.beta, fresh.beta) < (1e-5 if dtype == torch.float32 else 1e-9)


def test_add_a_add_b_remove_a_equals_b_alone_for_every_row_layout():
    g = torch.Generator().manual_seed(2)
    a, b = torch.randn(30, 4, generator=g, dtype=f64) + 3, torch.randn(20, 4, generator=g, dtype=f64)
    ta, tb = torch.randn(30, 2, generator=g, dtype=f64), torch.randn(20, 2, generator=g, dtype=f64)
    wa, wb = torch.rand(30, generator=g, dtype=f64), torch.rand(20, generator=g, dtype=f64)
    ia, ib = torch.randint(0, 2, (30,), generator=g), torch.randint(0, 2, (20,), generator=g)
    for kwargs in ({"groups": 1, "outputs": 2}, {"groups": 2, "outputs": 1}):
        for use_index in (False, True) if kwargs["groups"] == 2 else (False,):
            ka = {"index": ia, "weight": wa} if use_index else {"weight": wa}
            kb = {"index": ib, "weight": wb} if use_index else {"weight": wb}
            tca, tcb = (ta[:, :1], tb[:, :1]) if use_index else (ta, tb)
            stats = NormalEquations(in_features=4, **kwargs).add_rows_(a, tca, **ka).add_rows_(b, **kb)
            stats.remove_rows_(a, **ka)
            alone = NormalEquations(in_features=4, **kwargs).add_rows_(b, **kb)
            for name in ("gram", "group_weight", "total_weight"):
                assert rel_err(getattr(stats, name), getattr(alone, name)) < 1e-10, (kwargs, use_index, name)
            stats.reset_targets_().add_targets_(b, tcb, **kb)
            alone.add_targets_(b, tcb, **kb)
            assert torch.equal(stats.rhs, alone.rhs) and torch.equal(stats.sq_targets, alone.sq_targets)


def test_rows_for_every_group_share_the_gram_and_split_the_targets():
    phi, t = torch.randn(15, 3, dtype=f64), torch.randn(15, 2, dtype=f64)
    both = NormalEquations(in_features=3, groups=2).add_rows_(phi, t)
    for k in range(2):
        one = NormalEquations(in_features=3).add_rows_(phi, t[:, k : k + 1])
        torch.testing.assert_close(both.gram[k], one.gram[0], rtol=1e-14, atol=0)
        torch.testing.assert_close(both.rhs[k], one.rhs[0], rtol=1e-14, atol=0)
        # Sums over differently laid-out tensors may round differently (SIMD order follows alignment).
        torch.testing.assert_close(both.sq_targets[k], one.sq_targets[0], rtol=1e-14, atol=0)
        assert both.group_weight[k] == 15
    assert float(both.total_weight) == 15  # each row counted once


@pytest.mark.parametrize("dtype, tol", [(torch.float32, 1e-5), (f64, 1e-13)])
def test_targets_in_chunks_in_the_features_dtype_match_a_float64_product(dtype, tol):
    g = torch.Generator().manual_seed(3)
    n = 2 * CHUNK_ROWS + 123
    phi = torch.randn(n, 8, generator=g).to(dtype)
    t, w = torch.randn(n, 1, generator=g).to(dtype), torch.rand(n, generator=g, dtype=f64)
    index = torch.randint(0, 3, (n,), generator=g)
    stats = NormalEquations(in_features=8, groups=3).add_targets_(phi, t, index=index, weight=w)
    x = torch.cat([phi.to(f64), torch.ones(n, 1, dtype=f64)], 1)
    for k in range(3):
        rows = index == k
        expected = x[rows].T @ (w[rows, None] * t[rows].to(f64))
        assert rel_err(stats.rhs[k], expected) < tol
        torch.testing.assert_close(stats.sq_targets[k], (w[rows] * t[rows, 0].to(f64) ** 2).sum(), rtol=1e-12, atol=0)
    assert float(stats.total_weight) == 0 and stats.gram_version == 0  # the Gram was not touched


def test_gram_version_changes_with_the_gram_only():
    stats = NormalEquations(in_features=2)
    seen = [stats.gram_version]

    def changed():
        seen.append(stats.gram_version)
        return seen[-1] != seen[-2]

    stats.add_rows_(torch.ones(3, 2), torch.ones(3, 1))
    assert changed()
    stats.reset_targets_().add_targets_(torch.ones(3, 2), torch.ones(3, 1))
    assert not changed()
    for update in (
        lambda: stats.remove_rows_(torch.ones(1, 2)),
        lambda: stats.decay_(0.5),
        lambda: stats.load_state_dict(stats.state_dict()),
        stats.reset_,
    ):
        update()
        assert changed()
    stats.all_reduce_()  # no process group: nothing happens
    assert not changed()


def test_group_rows_are_the_rows_behind_the_statistics():
    g = torch.Generator().manual_seed(4)
    phi, t = torch.randn(25, 3, generator=g, dtype=f64), torch.randn(25, 1, generator=g, dtype=f64)
    index, w = torch.randint(0, 2, (25,), generator=g), torch.rand(25, generator=g, dtype=f64)
    stats = NormalEquations(in_features=3, groups=2).add_rows_(phi, t, index=index, weight=w)
    for k, (h, y) in enumerate(stats.group_rows(phi, t, index=index, weight=w)):
        torch.testing.assert_close(h.T @ h, stats.gram[k], rtol=1e-12, atol=1e-14)
        torch.testing.assert_close(h.T @ y, stats.rhs[k], rtol=1e-12, atol=1e-14)


def test_bad_rows_are_refused_before_anything_is_written():
    stats = NormalEquations(in_features=2, groups=2).add_rows_(torch.ones(2, 2), index=torch.tensor([0, 1]))
    before = {k: v.clone() for k, v in stats.state_dict().items()}
    cases = [
        (TypeError, "floating point tensor", lambda: stats.add_rows_(torch.ones(2, 2, dtype=torch.long))),
        (ValueError, r"shape \(N, 2\), got \(2, 3\)", lambda: stats.add_rows_(torch.ones(2, 3))),
        (ValueError, r"index must have shape \(2,\)", lambda: stats.add_rows_(torch.ones(2, 2), index=torch.zeros(3, dtype=torch.long))),
        (ValueError, r"index must lie in \[0, 2\), got range \[0, 5\]", lambda: stats.remove_rows_(torch.ones(2, 2), index=torch.tensor([0, 5]))),
        (TypeError, "index must be an integer tensor", lambda: stats.add_rows_(torch.ones(1, 2), index=torch.tensor([0.0]))),
        (ValueError, r"targets must have shape \(2, 2\)", lambda: stats.add_rows_(torch.ones(2, 2), torch.ones(2, 1))),
        (ValueError, r"targets must have shape \(2, 1\)", lambda: stats.add_targets_(torch.ones(2, 2), torch.ones(2, 2), index=torch.tensor([0, 1]))),
        (ValueError, "targets contain NaN", lambda: stats.add_rows_(torch.ones(1, 2), torch.full((1, 2), float("inf")))),
        (ValueError, r"weight must be a tensor of shape \(2,\)", lambda: stats.add_rows_(torch.ones(2, 2), weight=torch.ones(2, 1))),
        (ValueError, "weights must be non-negative", lambda: stats.add_rows_(torch.ones(1, 2), weight=torch.tensor([-1.0]))),
        (ValueError, "group 1's weight negative: it holds 1, the rows weigh 2", lambda: stats.remove_rows_(torch.ones(2, 2), index=torch.tensor([1, 1]))),
        (ValueError, "group 0's weight negative", lambda: stats.remove_rows_(torch.ones(2, 2))),
        (ValueError, r"decay factor must be in \(0, 1\], got 1.5", lambda: stats.decay_(1.5)),
    ]
    for error, match, call in cases:
        with pytest.raises(error, match=match):
            call()
    assert all(torch.equal(v, before[k]) for k, v in stats.state_dict().items())
    for kwargs, match in (({"in_features": 0}, "in_features must be a positive int"), ({"in_features": 1, "groups": 0}, "groups")):
        with pytest.raises(ValueError, match=match):
            NormalEquations(**kwargs)
    with pytest.raises(TypeError, match="dtype must be a floating"):
        NormalEquations(in_features=1, dtype=torch.int64)


def test_removal_within_rounding_of_the_whole_group_is_accepted():
    g = torch.Generator().manual_seed(5)
    phi, w = torch.randn(1000, 3, generator=g, dtype=f64), torch.rand(1000, generator=g, dtype=f64) * 1e3
    stats = NormalEquations(in_features=3)
    for sl in (slice(0, 333), slice(333, 1000)):
        stats.add_rows_(phi[sl], weight=w[sl])
    stats.remove_rows_(phi, weight=w)  # one chunk in, another summation order out
    assert abs(float(stats.group_weight[0])) < 1e-9 * float(w.sum())
    assert float(stats.gram.abs().max()) < 1e-9 * float((w[:, None] * phi**2).sum())


def held_and_formed(groups=3, width=6, hold_rows=20):
    return (NormalEquations(in_features=width, groups=groups, hold_rows=rows) for rows in (hold_rows, 0))


@pytest.mark.parametrize("grouped, weighted", [(True, False), (True, True), (False, True)])
def test_held_rows_give_the_statistics_of_a_formed_gram(grouped, weighted):
    g = torch.Generator().manual_seed(1)
    held, formed = held_and_formed(hold_rows=21)  # without groups every group gets all 21 rows
    for n in (7, 5, 9):
        phi = torch.randn(n, 6, generator=g)
        index = torch.randint(0, 3, (n,), generator=g) if grouped else None
        w = torch.rand(n, generator=g, dtype=f64) if weighted else None
        t = torch.randn(n, 1 if grouped else 3, generator=g)
        for stats in (held, formed):
            stats.add_rows_(phi, t, index=index, weight=w)
    assert held.held_rows() is not None
    for k, rows in enumerate(held.held_rows()):
        torch.testing.assert_close(rows.T @ rows, formed.gram[k], rtol=1e-12, atol=1e-12)
    held.decay_(0.25)
    formed.decay_(0.25)
    for name in NormalEquations.BUFFERS:  # reading the Gram forms it: the same statistics
        torch.testing.assert_close(getattr(held, name), getattr(formed, name), rtol=1e-12, atol=1e-12)
    assert held.held_rows() is None


def test_holding_ends_past_its_rows_and_on_removal_and_resumes_after_reset():
    phi, index = torch.randn(30, 6, dtype=f64), torch.zeros(30, dtype=torch.long)
    held, formed = held_and_formed()
    for stats in (held, formed):
        stats.add_rows_(phi[:20], index=index[:20])
    assert held.held_rows()[0].shape == (20, 7) and held.held_rows()[1].shape == (0, 7)
    held.add_rows_(phi[20:], index=index[20:])  # 30 rows in group 0: over the 20 it may hold
    formed.add_rows_(phi[20:], index=index[20:])
    assert held.held_rows() is None
    torch.testing.assert_close(held.gram, formed.gram, rtol=1e-12, atol=1e-12)
    held.reset_().add_rows_(phi[:5], index=index[:5])
    assert held.held_rows() is not None
    held.remove_rows_(phi[:2], index=index[:2])  # removing subtracts from the formed Gram
    assert held.held_rows() is None
    expected = torch.cat([phi[2:5], torch.ones(3, 1, dtype=f64)], 1)
    torch.testing.assert_close(held.gram[0], expected.T @ expected, rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="hold_rows must be a non-negative int, got -2"):
        NormalEquations(in_features=6, hold_rows=-2)


def test_a_state_dict_saves_the_held_rows_instead_of_their_gram_and_loads_them_held_or_formed(tmp_path):
    phi, t = torch.randn(8, 6, dtype=f64), torch.randn(8, 1, dtype=f64)
    index = torch.tensor([0, 0, 2, 0, 2, 0, 2, 0])
    held = NormalEquations(in_features=6, groups=3, hold_rows=20).add_rows_(phi, t, index=index)
    state = held.state_dict()
    assert held.held_rows() is not None  # saving does not form the Gram
    assert state["gram"].numel() == 0
    assert [tuple(state[f"held_rows.{k}"].shape) for k in range(3)] == [(5, 7), (0, 7), (3, 7)]
    torch.save(state, tmp_path / "held.pt")
    state = torch.load(tmp_path / "held.pt")
    expected = NormalEquations(in_features=6, groups=3).add_rows_(phi, t, index=index)
    still_held = NormalEquations(in_features=6, groups=3, hold_rows=20)
    still_held.load_state_dict(state.copy())
    for k, rows in enumerate(still_held.held_rows()):
        torch.testing.assert_close(rows, held.held_rows()[k], rtol=0, atol=0)
    formed = NormalEquations(in_features=6, groups=3).add_rows_(phi[:2], index=index[:2])  # a Gram to replace
    formed.load_state_dict(state.copy())  # it holds no rows: their Gram is formed
    for stats in (still_held, formed):
        for name in NormalEquations.BUFFERS:
            torch.testing.assert_close(getattr(stats, name), getattr(expected, name), rtol=1e-12, atol=1e-12)
    assert formed.held_rows() is None
    too_few = NormalEquations(in_features=6, groups=3, hold_rows=4)  # group 0's 5 rows are over its 4
    too_few.load_state_dict(state.copy())
    assert too_few.held_rows() is None
    torch.testing.assert_close(too_few.gram, expected.gram, rtol=1e-12, atol=1e-12)
    narrow = NormalEquations(in_features=5, groups=3, hold_rows=20)
    with pytest.raises(RuntimeError, match=r"held_rows: expected 3 tensors of shape \(N, 6\), got shapes "
                                           r"\[\(5, 7\), \(0, 7\), \(3, 7\)\]"):
        narrow.load_state_dict(state.copy())
    with pytest.raises(RuntimeError, match=r"gram: expected an empty Gram beside held rows, got shape \(3, 7, 7\)"):
        NormalEquations(in_features=6, groups=3, hold_rows=20).load_state_dict({**state, "gram": expected.gram})
