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
    world size and the rendezvous from the environment torchrun sets; ``torchrun ... -m
    torchrl_elm train`` does it itself (:func:`join_launch`). Every collective here goes through
    :func:`collective`, so a rank that died ends the others with a
    :class:`~torchrl_elm.errors.CollectiveFailed` naming the collective, not a hang.
"""

from __future__ import annotations

import contextlib
import datetime
import os
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import torch
import torch.distributed as dist

from torchrl_elm.errors import CollectiveFailed, one_line

if TYPE_CHECKING:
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


def rank() -> int:
    """This process's rank (0 when not distributed)."""
    return dist.get_rank() if is_distributed() else 0


def world_size() -> int:
    """Number of processes in the run (1 when not distributed)."""
    return dist.get_world_size() if is_distributed() else 1


def join_launch(timeout_s: float) -> bool:
    """Joins the gloo group of a ``torchrun`` launch (``WORLD_SIZE`` > 1 in the environment); whether it did.

    Nothing happens outside such a launch, or when a process group exists already (the caller's).
    """
    if is_distributed() or int(os.environ.get("WORLD_SIZE", "1")) <= 1:
        return False
    init_gloo(timeout_s=timeout_s)
    return True


@contextlib.contextmanager
def collective(what: str) -> Iterator[None]:
    """Turns a failed ``torch.distributed`` call in the block into :class:`~torchrl_elm.errors.CollectiveFailed`.

    Gloo raises a bare RuntimeError when a collective times out or a peer's connection closes;
    the run ends with one line naming ``what`` instead.
    """
    try:
        yield
    except RuntimeError as err:
        raise CollectiveFailed(f"the {what} collective failed on rank {dist.get_rank()} ({one_line(err)[:160]}): "
                               "a rank probably died, or stalled past dist_timeout_s; see its log") from err


def broadcast_object(obj: Any, what: str) -> Any:
    """Rank 0's ``obj`` on every rank (``obj`` itself when not distributed)."""
    if not is_distributed():
        return obj
    box = [obj]
    with collective(what):
        dist.broadcast_object_list(box, src=0)
    return box[0]


def gather_objects(obj: Any, what: str) -> list[Any]:
    """Every rank's ``obj``, in rank order (``[obj]`` when not distributed)."""
    if not is_distributed():
        return [obj]
    gathered = [None] * dist.get_world_size()
    with collective(what):
        dist.all_gather_object(gathered, obj)
    return gathered


def any_rank(flag: bool, what: str) -> bool:
    """Whether ``flag`` is true on some rank (``flag`` when not distributed)."""
    if not is_distributed():
        return flag
    value = torch.tensor(int(flag))
    with collective(what):
        dist.all_reduce(value, op=dist.ReduceOp.MAX)
    return bool(value)


def broadcast_module_(module: torch.nn.Module, what: str) -> torch.nn.Module:
    """Loads rank 0's state (parameters and buffers) into ``module`` on every rank; returns it."""
    if is_distributed():
        module.load_state_dict(broadcast_object(module.state_dict() if rank0() else None, what))
    return module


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
