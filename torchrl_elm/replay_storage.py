"""Where a run's replay lives: in RAM (``LazyTensorStorage``) or in memory-mapped files (``LazyMemmapStorage``).

With ``replay_storage: memmap`` every stored tensor (cached features, actions, rewards, flags) is
a file that the OS pages in and out, so the replay may be larger than RAM (at the price of disk
reads when it is not in the page cache). Each buffer gets a fresh folder
``torchrl_elm-replay-XXXXXXXX/`` inside ``replay_dir`` (None: the system temp folder,
``$TMPDIR``), so runs sharing a folder never share files. TorchRL deletes it when the buffer is
garbage-collected or the process exits (SIGINT / SIGTERM included); a killed process leaves it.
It is never the run folder: the staging folder becomes the finished run, which would then carry
the replay. The replay is saved into ``checkpoint.pt``, and a resumed run writes a new copy.

TorchRL's own default (``LazyMemmapStorage`` without a folder) maps anonymous memory, which is
RAM and swap, not files: that is why a folder is always given.

Examples:
    >>> import tempfile
    >>> import torch
    >>> from tensordict import TensorDict
    >>> from torchrl.data import TensorDictReplayBuffer
    >>> from torchrl_elm.config import load_config
    >>> cfg = load_config(env="CartPole-v1", replay_storage="memmap", replay_dir=tempfile.mkdtemp(), buffer_size=8)
    >>> buffer = TensorDictReplayBuffer(storage=make_storage(cfg))
    >>> _ = buffer.extend(TensorDict(x=torch.arange(3.0), batch_size=[3]))
    >>> Path(buffer.storage[:3]["x"].filename).parent.parent == Path(cfg.replay_dir)
    True
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from torchrl.data import LazyMemmapStorage, LazyTensorStorage, TensorStorage

from torchrl_elm.config import TrainConfig

__all__ = ["make_storage"]


def make_storage(cfg: TrainConfig) -> TensorStorage:
    """An empty storage of ``cfg.buffer_size`` transitions, in RAM or memory-mapped (``cfg.replay_storage``)."""
    if cfg.replay_storage == "memory":
        return LazyTensorStorage(cfg.buffer_size)
    if cfg.replay_dir is not None:
        Path(cfg.replay_dir).mkdir(parents=True, exist_ok=True)
    scratch = tempfile.mkdtemp(prefix="torchrl_elm-replay-", dir=cfg.replay_dir)
    return LazyMemmapStorage(cfg.buffer_size, scratch_dir=scratch, auto_cleanup=True)
