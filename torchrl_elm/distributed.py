"""Data-parallel closed-form fitting: ranks accumulate their shares, the statistics are summed.

The normal equations add up across shards, so a closed-form fit is data-parallel for the price
of one all-reduce of ``K·L'²`` numbers per solve: every rank accumulates its share of the data
into its :class:`~torchrl_elm.modules.LstsqHead`, ``head.all_reduce_stats_()`` sums the
statistics, and every rank's ``solve_()`` gives the β of one process fed all of it.
``LstsqQLoss(..., all_reduce_stats=True)`` does the same inside each fitted-Q round.

Examples:
    >>> import torch
    >>> from torchrl_elm.modules import LstsqHead
    >>> head = LstsqHead(in_features=2, out_features=1)
    >>> _ = head.accumulate(torch.randn(10, 2), torch.randn(10))   # this rank's share
    >>> _ = head.all_reduce_stats_().solve_()                      # a no-op sum in one process
    >>> is_distributed(), rank0()
    (False, True)

    Started by ``torchrun --nproc-per-node 2 script.py``, ``init_gloo()`` reads the rank, the
    world size and the rendezvous from the environment torchrun sets.
"""

from __future__ import annotations

import contextlib
import datetime
from collections.abc import Iterator

import torch.distributed as dist

from torchrl_elm.modules.normal_equations import NormalEquations


def init_gloo(
    *, rank: int | None = None, world_size: int | None = None, init_method: str | None = None, timeout_s: float = 60.0
) -> None:
    """Joins a CPU (``gloo``) process group; a rendezvous that does not complete in time raises.

    Args:
        rank: this process's rank (None: ``RANK`` from the environment, as torchrun sets it).
        world_size: number of processes (None: ``WORLD_SIZE`` from the environment).
        init_method: rendezvous URL, e.g. ``"file:///tmp/rendezvous"`` or ``"tcp://host:port"``
            (None: ``env://``, torchrun's ``MASTER_ADDR`` / ``MASTER_PORT``).
        timeout_s: seconds to wait for the other ranks, at the rendezvous and at every collective.
    """
    if not timeout_s > 0:
        raise ValueError(f"timeout_s must be positive, got {timeout_s!r}")
    if dist.is_initialized():
        raise RuntimeError("a torch.distributed process group is already initialised")
    kwargs = {} if rank is None else {"rank": rank}
    if world_size is not None:
        kwargs["world_size"] = world_size
    dist.init_process_group(
        "gloo", init_method=init_method, timeout=datetime.timedelta(seconds=timeout_s), **kwargs
    )


def is_distributed() -> bool:
    """Whether a ``torch.distributed`` process group is initialised (then statistics are summed)."""
    return dist.is_available() and dist.is_initialized()


def rank0() -> bool:
    """Whether this process writes the run's files: rank 0, or the only process."""
    return not is_distributed() or dist.get_rank() == 0


@contextlib.contextmanager
def gram_summed_over_ranks(stats: NormalEquations, group: dist.ProcessGroup | None = None) -> Iterator[None]:
    """Within the block ``stats``' Gram and weights hold their sum over ranks; after it, this rank's own.

    A Gram that follows this rank's share of a replay (``add_rows_`` / ``remove_rows_``) must
    stay this rank's: summed in place at every solve, it would count the other ranks' rows again
    each time. The block costs one copy of the Gram; not distributed, it changes nothing.
    """
    if not is_distributed():
        yield
        return
    own = {name: getattr(stats, name).clone() for name in stats.GRAM_BUFFERS}
    stats.all_reduce_(group, part="gram")
    try:
        yield
    finally:
        stats.load_state_dict(own, strict=False)  # also moves gram_version on
