"""Atomic save/load of a whole agent: encoder buffers, β, target β, statistics, config, RNG.

A checkpoint is one ``torch.save`` file of tensors and plain Python values only, so it loads with
``torch.load(weights_only=True)``: a foreign or tampered file cannot run code when it is read.

Examples:
    >>> import tempfile
    >>> folder = tempfile.mkdtemp()
    >>> path = save_checkpoint(folder, {"config": {}, "loss": {}, "exploration": {}, "rng": rng_state()})
    >>> set_rng_state(load_checkpoint(folder)["rng"])
    >>> path.name
    'checkpoint.pt'
"""

from __future__ import annotations

import pickle
import random
from pathlib import Path
from typing import Any

import numpy as np
import torch

from torchrl_elm.atomic_files import write_atomic
from torchrl_elm.errors import CheckpointError

CHECKPOINT_NAME = "checkpoint.pt"

_REQUIRED = ("config", "loss", "exploration")

_NUMPY_ARRAYS = [np.ndarray, np.dtype, *(type(np.dtype(t)) for t in ("uint32", "int64", "float64")),
                 (np._core if hasattr(np, "_core") else np.core).multiarray._reconstruct]
"""What older checkpoints' NumPy RNG state needs to load with ``weights_only=True``."""


def rng_state() -> dict[str, Any]:
    """Python, NumPy and torch RNG states, as tensors and plain values."""
    name, keys, pos, has_gauss, cached = np.random.get_state()
    return {
        "python": random.getstate(),
        "numpy": {"name": name, "keys": torch.from_numpy(keys.astype(np.int64)), "pos": int(pos),
                  "has_gauss": int(has_gauss), "cached_gaussian": float(cached)},
        "torch": torch.get_rng_state(),
    }


def set_rng_state(state: dict[str, Any]) -> None:
    """Restores the states :func:`rng_state` returned."""
    random.setstate(state["python"])
    numpy = state["numpy"]
    np.random.set_state((numpy["name"], numpy["keys"].numpy().astype(np.uint32), numpy["pos"],
                         numpy["has_gauss"], numpy["cached_gaussian"]))
    torch.set_rng_state(state["torch"])


def _path(path: str | Path) -> Path:
    path = Path(path)
    return path / CHECKPOINT_NAME if path.is_dir() else path


def save_checkpoint(path: str | Path, payload: dict[str, Any]) -> Path:
    """Writes ``payload`` with ``torch.save`` to a temporary file, then renames it into place.

    A crash mid-write leaves the previous checkpoint intact. ``path`` may be a folder, in which
    case ``checkpoint.pt`` inside it is written.
    """
    path = _path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_atomic(path, lambda handle: torch.save(payload, handle))


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """Reads a checkpoint file, or ``checkpoint.pt`` in a run folder.

    Raises:
        FileNotFoundError: when there is no such file.
        CheckpointError: when the file is empty, truncated, corrupt, or not a torchrl_elm
            checkpoint (the message names the file and what is wrong).
    """
    path = _path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint at {str(path)!r}")
    if path.stat().st_size == 0:
        raise CheckpointError(f"{str(path)!r} is empty, not a torchrl_elm checkpoint")
    try:
        with torch.serialization.safe_globals(_NUMPY_ARRAYS):  # the RNG state of older checkpoints
            payload = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as err:
        raise CheckpointError(f"{str(path)!r} is not a torchrl_elm checkpoint (not a torch.save file of "
                              "tensors and plain values)") from err
    except Exception as err:  # torch.load of arbitrary bytes raises anything (KeyError, IndexError, ...)
        raise CheckpointError(f"{str(path)!r} is truncated or corrupt, not a readable checkpoint "
                              f"({type(err).__name__})") from err
    if not isinstance(payload, dict):
        raise CheckpointError(f"{str(path)!r} is not a torchrl_elm checkpoint (it holds a {type(payload).__name__})")
    for key in _REQUIRED:
        if key not in payload:
            raise CheckpointError(f"{str(path)!r} is not a torchrl_elm checkpoint (missing {key!r})")
    return payload
