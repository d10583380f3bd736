"""What an unfinished run needs besides the agent to continue exactly: replay, envs mid-episode.

Captured at a batch boundary, as tensors and plain values (the checkpoint loads with
``weights_only=True``):

* the replay buffer's filled rows (cached features, actions, rewards, flags) and its writer's
  cursor and write count; a Gram-tracked replay's Gram is in the loss's state and is restored
  from there, not re-accumulated;
* the collector: TorchRL keeps the step in progress — the observation to act on, the
  ``StepCounter`` / ``RewardSum`` values, the trajectory ids — in its carrier tensordict
  (``Collector._carrier``, TorchRL 0.14), plus its frame and batch counters and the
  transforms' buffers (``CatFrames``);
* the Gymnasium envs themselves, mid-episode, pickled into a uint8 tensor (this project's envs
  and Gymnasium's classic-control envs are plain Python and NumPy). It is unpickled only when a
  run is resumed, from its own run folder. An env that cannot be pickled is not saved: the
  resumed run then starts new episodes (and differs from an uninterrupted one from there on).

Examples:
    >>> from tensordict import TensorDict
    >>> from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
    >>> buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(4))
    >>> _ = buffer.extend(TensorDict({"x": torch.arange(6.0)}, batch_size=[6]))  # wraps around
    >>> copy = TensorDictReplayBuffer(storage=LazyTensorStorage(4))
    >>> restore_replay(copy, replay_state(buffer))
    >>> _ = buffer.extend(TensorDict({"x": torch.tensor([9.0])}, batch_size=[1]))
    >>> _ = copy.extend(TensorDict({"x": torch.tensor([9.0])}, batch_size=[1]))
    >>> copy.storage[:4]["x"].tolist() == buffer.storage[:4]["x"].tolist() == [4.0, 5.0, 9.0, 3.0]
    True
"""

from __future__ import annotations

import logging
import pickle
from typing import Any

import torch
from tensordict import TensorDict
from torchrl.collectors import Collector
from torchrl.data import TensorDictReplayBuffer
from torchrl.envs import EnvBase, TransformedEnv
from torchrl.envs.batched_envs import BatchedEnvBase

log = logging.getLogger(__name__)


def replay_state(buffer: TensorDictReplayBuffer) -> dict[str, Any]:
    """The buffer's filled rows (in storage order) and its writer's position.

    ``torch.save`` of a view writes the whole tensor it views, so a partly filled buffer's rows
    are copied first; a full one is saved as it is, without a second copy in memory. A memmap
    storage's rows are saved as plain tensors over the same mapped memory (a ``weights_only``
    load refuses ``MemoryMappedTensor``).
    """
    n = len(buffer)
    rows = buffer.storage[:n]
    if n < buffer.storage.max_size:
        rows = rows.clone()
    rows = rows.apply(lambda t: t.as_subclass(torch.Tensor))
    return {"rows": rows.to_dict(), "length": n, "writer": buffer.writer.state_dict()}


def restore_replay(buffer: TensorDictReplayBuffer, state: dict[str, Any]) -> None:
    """Refills an empty buffer from :func:`replay_state`: same rows, same slots, same next write."""
    if len(buffer):
        raise ValueError(f"restore_replay needs an empty buffer, got {len(buffer)} rows")
    if state["length"]:
        buffer.extend(TensorDict(state["rows"], batch_size=[state["length"]]))
    buffer.writer.load_state_dict(state["writer"])


def _gym_holders(env: EnvBase) -> list[EnvBase]:
    """The TorchRL wrappers whose ``_env`` is a Gymnasium env (one, or one per serial sub-env)."""
    base = env.base_env if isinstance(env, TransformedEnv) else env
    if isinstance(base, BatchedEnvBase):
        return [e.base_env if isinstance(e, TransformedEnv) else e for e in base._envs]
    return [base]


def collector_state(collector: Collector, env: EnvBase) -> dict[str, Any]:
    """The collector's step in progress and counters, and ``env``'s Gymnasium envs, pickled."""
    counters = {k: v for k, v in collector.state_dict().items() if k not in ("policy_state_dict", "env_state_dict")}
    try:
        blob = pickle.dumps([holder._env for holder in _gym_holders(env)])
        envs = torch.frombuffer(bytearray(blob), dtype=torch.uint8)
    except Exception as err:  # an env holding a socket, a renderer, a lambda, ...
        log.warning("the env state cannot be saved (%s): a resumed run will start new episodes", err)
        envs = None
    carrier = collector._carrier
    return {
        "counters": counters,
        "transforms": env.transform.state_dict() if isinstance(env, TransformedEnv) else {},
        "carrier": carrier.to_dict(),
        "carrier_shape": list(carrier.batch_size),
        "envs": envs,
    }


def restore_collector(collector: Collector, env: EnvBase, state: dict[str, Any]) -> None:
    """Puts a new collector on a new env back where :func:`collector_state` left the old ones.

    Without saved envs only the counters are restored, and the episodes start afresh.
    """
    collector.load_state_dict(state["counters"], strict=False)
    if isinstance(env, TransformedEnv):
        env.transform.load_state_dict(state["transforms"])
    if state["envs"] is None:
        return
    gym_envs = pickle.loads(state["envs"].numpy().tobytes())
    holders = _gym_holders(env)
    if len(gym_envs) != len(holders):
        raise ValueError(f"the checkpoint holds {len(gym_envs)} envs, the run has {len(holders)}")
    for holder, gym_env in zip(holders, gym_envs, strict=True):
        holder._env.close()
        holder._env = gym_env
    old = collector._carrier
    collector._carrier = TensorDict(state["carrier"], batch_size=state["carrier_shape"], device=old.device)
    if "traj_pool" in state["counters"]:  # load_state_dict drew ids for a fresh trajectory: undo that
        collector._traj_pool.load_state_dict(state["counters"]["traj_pool"])
