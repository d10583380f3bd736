"""Sharded accumulation + all_reduce_stats_ gives the single-process β (2 gloo ranks)."""

from __future__ import annotations

import torch
import torch.distributed as dist
import torch.multiprocessing as mp

from torchrl_elm.modules import LstsqHead


def _data():
    g = torch.Generator().manual_seed(0)
    phi = torch.randn(90, 6, generator=g, dtype=torch.float64)
    return phi, torch.randn(90, generator=g, dtype=torch.float64), torch.randint(0, 3, (90,), generator=g)


def _worker(rank: int, world: int, init_file: str, out_file: str) -> None:
    dist.init_process_group("gloo", init_method=f"file://{init_file}", rank=rank, world_size=world)
    phi, y, action = _data()
    head = LstsqHead(in_features=6, out_features=3, per_output=True)
    head.accumulate(phi[rank::world], y[rank::world], action=action[rank::world])
    head.all_reduce_stats_().solve_()
    if rank == 0:
        torch.save(head.beta, out_file)
    dist.destroy_process_group()


def test_two_ranks_match_one_process(tmp_path):
    out = tmp_path / "beta.pt"
    mp.spawn(_worker, args=(2, str(tmp_path / "init"), str(out)), nprocs=2, join=True)
    phi, y, action = _data()
    single = LstsqHead(in_features=6, out_features=3, per_output=True).accumulate(phi, y, action=action)
    torch.testing.assert_close(torch.load(out), single.solve_().beta, rtol=1e-12, atol=1e-14)


def test_all_reduce_without_process_group_is_a_no_op():
    head = LstsqHead(in_features=2, out_features=1).accumulate(torch.ones(3, 2), torch.ones(3, 1))
    before = head.gram.clone()
    assert torch.equal(head.all_reduce_stats_().gram, before)
