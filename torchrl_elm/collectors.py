"""The collector of a training run: one TorchRL ``Collector``, or K worker processes.

With ``collectors`` = K > 1, TorchRL's ``MultiSyncCollector`` runs K worker processes, each
stepping its own ``num_envs`` envs (:func:`worker_env`, seeded apart by :func:`env_seeds`) with
its copy of the exploring policy; each batch is their K equal shares stacked. The policy's
parameters and buffers (β or the DQN's network, and ε, an ``EGreedyModule`` buffer) are in
shared memory; after every update :func:`sync_workers` copies them there
(``update_policy_weights_()``), and the workers, idle between batches, step with them from the
next batch on. The warm-up's random frames come from the main process's own envs.

Examples:
    >>> from torchrl_elm.config import load_config
    >>> env_seeds(load_config(num_envs=2), rank=0)
    (0, [])
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager
from functools import partial

import torch
from torchrl.collectors import BaseCollector, Collector, MultiSyncCollector
from torchrl.envs import EnvBase

from torchrl_elm.config import TrainConfig
from torchrl_elm.distributed import rank
from torchrl_elm.pipeline import make_env


def make_collector(cfg: TrainConfig, env: EnvBase, policy, *, frames_per_batch: int) -> BaseCollector:
    """An endless (``total_frames=-1``) collector of ``frames_per_batch`` frames a batch: on ``env``
    with one collector, else a ``MultiSyncCollector`` of ``cfg.collectors`` workers (their
    batches stacked, worker-major), started with SIGINT blocked.

    The policies (Q-value actors, no recurrent state) need no env transforms, so none is
    registered: TorchRL's registration would append an ``InitTracker`` to ``env``, which then
    writes ``is_init`` at every step and makes the collector rebuild the env's specs (~0.1 s on a
    pixel env, a fifth of a recognition task's time to threshold)."""
    if cfg.collectors == 1:
        return Collector(env, policy, frames_per_batch=frames_per_batch, total_frames=-1,
                         auto_register_policy_transforms=False)
    makers = [partial(worker_env, cfg, seed) for seed in env_seeds(cfg, rank())[1]]
    with _sigint_blocked():
        return MultiSyncCollector(makers, policy, frames_per_batch=frames_per_batch, total_frames=-1,
                                  cat_results="stack", auto_register_policy_transforms=False)


def sync_workers(collector: BaseCollector | None) -> None:
    """The new β (or network) and ε, to a multi-process collector's workers (a no-op otherwise)."""
    if isinstance(collector, MultiSyncCollector):
        collector.update_policy_weights_()


def env_seeds(cfg: TrainConfig, rank: int) -> tuple[int, list[int]]:
    """The first env seed of a rank's own envs and of each collector worker's (none with one collector).

    Each set of ``num_envs`` envs takes ``num_envs`` consecutive seeds (see
    :func:`~torchrl_elm.pipeline.make_env`), so no two envs of a run share one; with one collector
    the seeds are those of a run without collectors.

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> env_seeds(load_config(num_envs=2, frames_per_batch=600, collectors=3), rank=1)
        (8, [10, 12, 14])
        >>> env_seeds(load_config(num_envs=2), rank=1)
        (2, [])
    """
    k = cfg.collectors
    first = cfg.seed + rank * cfg.num_envs * (1 if k == 1 else k + 1)
    return first, [first + (i + 1) * cfg.num_envs for i in range(k)] if k > 1 else []


def worker_env(cfg: TrainConfig, seed: int):
    """A collector worker's ``num_envs`` envs, made in the worker process, whose torch RNG (its
    ε-greedy draws) it seeds with ``seed`` too."""
    torch.manual_seed(seed)
    return make_env(cfg, seed=seed, num_envs=cfg.num_envs)


@contextmanager
def _sigint_blocked() -> Iterator[None]:
    """SIGINT blocked in this thread for the block, and so in the processes it starts, for good.

    A Ctrl-C reaches the whole process group: the collector workers never see it (from their
    first instruction on, before their imports), and the main process, which still receives it
    (in another thread, or once unblocked), stops at a batch boundary
    (:mod:`~torchrl_elm.stop_signals`) and shuts them down.
    """
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
