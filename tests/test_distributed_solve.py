"""Data-parallel closed-form fitting: two ``gloo`` ranks, each with half the data, solve the β of one process.

The ranks rendezvous through a file and time out after 60 s, so a broken launch fails instead of hanging.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
import torch.multiprocessing as mp
from tensordict import TensorDict
from tensordict.nn import TensorDictSequential
from torchrl.data import OneHot
from torchrl.modules import QValueActor

from torchrl_elm.distributed import init_gloo, is_distributed, rank0
from torchrl_elm.gram_replay import GramTrackedReplay
from torchrl_elm.modules import LstsqHead, RandomFeatures
from torchrl_elm.objectives import LstsqQLoss

WORLD = 2
L, A, OBS = 6, 3, 4


def _regression_data() -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    phi = torch.randn(400, L, generator=g, dtype=torch.float64)
    action = torch.randint(0, A, (400,), generator=g)
    target = phi @ torch.randn(L, generator=g, dtype=torch.float64) + action + 0.1 * torch.randn(400, generator=g)
    return phi, target, action


def _transitions(step: int, rank: int, n: int = 50) -> TensorDict:
    """Rank ``rank``'s batch of the ``step``-th collection (each rank collects its own)."""
    g = torch.Generator().manual_seed(100 * step + rank)
    return TensorDict({
        "observation": torch.randn(n, OBS, generator=g, dtype=torch.float64),
        "action": torch.nn.functional.one_hot(torch.randint(0, A, (n,), generator=g), A).bool(),
        "next": {"observation": torch.randn(n, OBS, generator=g, dtype=torch.float64),
                 "reward": torch.randn(n, 1, generator=g, dtype=torch.float64),
                 "done": torch.zeros(n, 1, dtype=torch.bool),
                 "terminated": torch.rand(n, 1, generator=g) < 0.1},
    }, batch_size=[n])


def _head() -> LstsqHead:
    return LstsqHead(in_features=L, out_features=A, per_output=True, ridge=1e-3)


def _fitted_q(*, all_reduce_stats: bool) -> tuple[LstsqQLoss, GramTrackedReplay]:
    net = QValueActor(TensorDictSequential(
        RandomFeatures(in_shape=OBS, num_features=L, seed=0),
        LstsqHead(in_features=L, out_features=A, per_output=True, ridge=1e-3)), spec=OneHot(A)).double()
    # float64 features: with float32 ones the targets' Φᵀt is summed in float32 (by design, see
    # NormalEquations.add_targets_), so two halves and one whole differ by ~1e-6 relative.
    loss = LstsqQLoss(net, gamma=0.9, bellman_iterations=3, all_reduce_stats=all_reduce_stats)
    # The third step evicts the first: on each rank, and (same rows) in one replay twice the size.
    return loss, GramTrackedReplay(loss, capacity=100)


def _fitted_q_betas(loss: LstsqQLoss, replay: GramTrackedReplay, batches_per_step: list[list[TensorDict]]) -> list:
    betas = []
    for batches in batches_per_step:
        for batch in batches:
            replay.extend(loss.cache_features_(batch))
        loss.solve_(replay.contents(), gram_kept=True)
        betas.append(loss.head.beta.clone())
    return betas


def _worker(rank: int, rendezvous: str, out: str) -> None:
    torch.set_num_threads(1)
    init_gloo(rank=rank, world_size=WORLD, init_method=rendezvous, timeout_s=60)
    phi, target, action = _regression_data()
    share = slice(rank, None, WORLD)
    head = _head().accumulate(phi[share], target[share], action=action[share])
    local_beta = head.solve_().beta.clone()
    head.all_reduce_stats_().solve_()

    loss, replay = _fitted_q(all_reduce_stats=True)
    q_betas = _fitted_q_betas(loss, replay, [[_transitions(step, rank)] for step in range(3)])
    torch.save({
        "beta": head.beta, "local_beta": local_beta, "q_betas": q_betas,
        "gram_weight": loss.head.total_weight.clone(), "flags": (is_distributed(), rank0()),
    }, Path(out) / f"rank{rank}.pt")
    torch.distributed.destroy_process_group()


def _rel(a: torch.Tensor, b: torch.Tensor) -> float:
    return float((a - b).norm() / b.norm())


@pytest.fixture(scope="module")
def ranks(tmp_path_factory) -> list[dict]:
    tmp = tmp_path_factory.mktemp("dist")
    mp.spawn(_worker, args=(f"file://{tmp / 'rendezvous'}", str(tmp)), nprocs=WORLD, join=True)
    return [torch.load(tmp / f"rank{r}.pt") for r in range(WORLD)]


def test_all_reduced_statistics_solve_the_single_process_beta(ranks):
    phi, target, action = _regression_data()
    reference = _head().accumulate(phi, target, action=action).solve_().beta
    for r in ranks:
        assert _rel(r["beta"], reference) < 1e-8
        assert _rel(r["local_beta"], reference) > 1e-3  # half the data alone gives another β
    assert [r["flags"] for r in ranks] == [(True, True), (True, False)]


def test_fitted_q_over_gram_tracked_replays_matches_one_process(ranks):
    loss, replay = _fitted_q(all_reduce_stats=False)
    whole = GramTrackedReplay(loss, capacity=WORLD * replay.capacity)
    reference = _fitted_q_betas(loss, whole, [[_transitions(step, r) for r in range(WORLD)] for step in range(3)])
    for r in ranks:
        for got, want in zip(r["q_betas"], reference, strict=True):
            assert _rel(got, want) < 1e-8
        assert float(r["gram_weight"]) == replay.capacity  # the head kept this rank's own Gram


def test_all_reduce_stats_refuses_online_mode():
    net = QValueActor(TensorDictSequential(
        RandomFeatures(in_shape=OBS, num_features=L, seed=0), _head()), spec=OneHot(A))
    with pytest.raises(ValueError, match="all_reduce_stats=True needs mode='fitted_q'"):
        LstsqQLoss(net, mode="online", all_reduce_stats=True)


def test_all_reduce_part_is_checked():
    with pytest.raises(ValueError, match="part must be 'all', 'gram' or 'targets', got 'rhs'"):
        _head().all_reduce_stats_(part="rhs")


def test_all_reduce_without_process_group_is_a_no_op():
    head = _head().accumulate(torch.ones(3, L), torch.ones(3), action=torch.tensor([0, 1, 2]))
    before = head.gram.clone()
    assert torch.equal(head.all_reduce_stats_().gram, before)
    assert not is_distributed() and rank0()


def test_init_gloo_needs_a_positive_timeout():
    with pytest.raises(ValueError, match="timeout_s must be positive, got 0"):
        init_gloo(rank=0, world_size=1, init_method="file:///nonexistent", timeout_s=0)
