"""A replay buffer of encoded transitions whose Gram statistics follow its contents."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torch import Tensor
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer, TensorStorage

from torchrl_elm.objectives.lstsq_q import LstsqQLoss


class GramTrackedReplay:
    """TorchRL's ring-buffer replay, with each transition's φφᵀ kept in its action's Gram.

    Features are frozen once the encoder is fitted, so the per-action Gram of the replay only
    changes by the transitions that enter and leave it: :meth:`extend` subtracts the rows the
    ring buffer is about to overwrite (``loss.forget_transitions_``), stores the batch and adds
    it (``loss.add_transitions_``). A fitted-Q solve over :meth:`contents` with
    ``loss.solve_(..., gram_kept=True)`` then re-accumulates only the targets, so its cost no
    longer grows with N·L².

    The buffer is a plain ``TensorDictReplayBuffer`` over ``storage`` (available as
    :attr:`buffer` for sampling); write into it only through :meth:`extend`.

    Args:
        loss: the closed-form loss whose head holds the statistics.
        capacity: transitions kept.
        storage: an empty TorchRL storage of ``capacity`` transitions (e.g. a
            ``LazyMemmapStorage``); None: a ``LazyTensorStorage`` in RAM.

    Examples:
        >>> from tensordict import TensorDict
        >>> from tensordict.nn import TensorDictSequential
        >>> from torchrl.data import OneHot
        >>> from torchrl.modules import QValueActor
        >>> from torchrl_elm.modules import LstsqHead, RandomFeatures
        >>> net = QValueActor(TensorDictSequential(
        ...     RandomFeatures(in_shape=4, num_features=8, seed=0),
        ...     LstsqHead(in_features=8, out_features=2, per_output=True)), spec=OneHot(2))
        >>> loss = LstsqQLoss(net, gamma=0.9)
        >>> replay = GramTrackedReplay(loss, capacity=50)
        >>> def batch(n):
        ...     return loss.cache_features_(TensorDict({"observation": torch.randn(n, 4),
        ...         "action": torch.nn.functional.one_hot(torch.randint(0, 2, (n,)), 2).bool(),
        ...         "next": {"observation": torch.randn(n, 4), "reward": torch.randn(n, 1),
        ...                  "done": torch.zeros(n, 1, dtype=torch.bool),
        ...                  "terminated": torch.zeros(n, 1, dtype=torch.bool)}}, batch_size=[n]))
        >>> for _ in range(3):
        ...     _ = replay.extend(batch(30))  # the third batch evicts 40 transitions
        >>> len(replay), float(loss.head.total_weight)
        (50, 50.0)
        >>> metrics = loss.solve_(replay.contents(), gram_kept=True)
    """

    def __init__(self, loss: LstsqQLoss, *, capacity: int, storage: TensorStorage | None = None) -> None:
        if not isinstance(loss, LstsqQLoss):
            raise TypeError(f"loss must be an LstsqQLoss, got {type(loss).__name__}")
        if isinstance(capacity, bool) or not isinstance(capacity, int) or capacity < 1:
            raise ValueError(f"capacity must be a positive int, got {capacity!r}")
        self.loss = loss
        self.capacity = capacity
        if storage is None:
            storage = LazyTensorStorage(capacity)
        elif storage.max_size != capacity or len(storage):
            raise ValueError(f"storage must be empty and hold {capacity} transitions, got "
                             f"{len(storage)} of {storage.max_size}")
        self.buffer = TensorDictReplayBuffer(storage=storage)

    def __len__(self) -> int:
        return len(self.buffer)

    def extend(self, batch: TensorDictBase) -> Tensor:
        """Stores ``batch`` (features cached), keeping the Gram in step; returns the indices written."""
        flat = batch.reshape(-1)
        n = flat.numel()
        if n > self.capacity:
            raise ValueError(f"a batch of {n} transitions does not fit a replay of capacity {self.capacity}")
        positions = (self.buffer.write_count + torch.arange(n)) % self.capacity
        evicted = positions[positions < len(self.buffer)]
        if evicted.numel():
            self.loss.forget_transitions_(self.buffer.storage[evicted])
        index = self.buffer.extend(flat)
        if not torch.equal(index.reshape(-1).cpu(), positions):
            raise RuntimeError("GramTrackedReplay needs the buffer's round-robin writer (writes landed elsewhere)")
        self.loss.add_transitions_(flat)
        return index

    def contents(self) -> TensorDictBase:
        """Every stored transition, as a view of the storage (in storage order)."""
        return self.buffer.storage[: len(self.buffer)]
