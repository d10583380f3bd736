"""Where a run's replay lives: in RAM (``LazyTensorStorage``) or in memory-mapped files (``LazyMemmapStorage``),
and pixel observations kept there as bytes.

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

A replay of images (the DQN's: it stores observations, not features) keeps each pixel as one
byte instead of four with :func:`pixels_as_bytes`, a replay-buffer transform: ``extend`` rounds
the ``[0, 1]`` frames to ``uint8`` and ``sample`` hands back ``float32`` again, so 50,000 RGB
transitions at 64 × 64 take 1.2 GB instead of 4.9 GB.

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

import torch
from tensordict.utils import NestedKey
from torchrl.data import LazyMemmapStorage, LazyTensorStorage, TensorStorage
from torchrl.envs import UnaryTransform

from torchrl_elm.config import TrainConfig

__all__ = ["make_storage", "pixels_as_bytes"]


def make_storage(cfg: TrainConfig) -> TensorStorage:
    """An empty storage of ``cfg.buffer_size`` transitions, in RAM or memory-mapped (``cfg.replay_storage``)."""
    if cfg.replay_storage == "memory":
        return LazyTensorStorage(cfg.buffer_size)
    if cfg.replay_dir is not None:
        Path(cfg.replay_dir).mkdir(parents=True, exist_ok=True)
    scratch = tempfile.mkdtemp(prefix="torchrl_elm-replay-", dir=cfg.replay_dir)
    return LazyMemmapStorage(cfg.buffer_size, scratch_dir=scratch, auto_cleanup=True)


def pixels_as_bytes(keys: list[NestedKey]) -> UnaryTransform:
    """A replay-buffer transform storing the ``[0, 1]`` images under ``keys`` as ``uint8``, sampled as ``float32``.

    Rounds to the nearest of 256 levels (an error of at most 1/510: a frame ``ToTensorImage``
    made from bytes comes back exactly; a resized one to within half a level). Rows that are
    already bytes are stored as they are and float rows are sampled as they are, so a replay
    restored from a checkpoint of either form reads the same.

    Examples:
        >>> from tensordict import TensorDict
        >>> from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
        >>> buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(4), transform=pixels_as_bytes(["pixels"]))
        >>> _ = buffer.extend(TensorDict(pixels=torch.tensor([[0.0, 0.5, 1.0]]), batch_size=[1]))
        >>> buffer.storage[:1]["pixels"]
        tensor([[  0, 128, 255]], dtype=torch.uint8)
        >>> buffer.sample(1)["pixels"]
        tensor([[0.0000, 0.5020, 1.0000]])
    """
    return UnaryTransform(in_keys=keys, out_keys=keys, in_keys_inv=keys, out_keys_inv=keys,
                          fn=_bytes_to_floats, inv_fn=_floats_to_bytes)


def _floats_to_bytes(pixels: torch.Tensor) -> torch.Tensor:
    if pixels.dtype == torch.uint8:
        return pixels
    return pixels.mul(255).round_().clamp_(0, 255).to(torch.uint8)


def _bytes_to_floats(pixels: torch.Tensor) -> torch.Tensor:
    return pixels.to(torch.float32).mul_(1 / 255) if pixels.dtype == torch.uint8 else pixels
