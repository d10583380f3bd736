"""Training runs: :func:`train` (one budget, then done), :func:`resume`, and the
:class:`TrainingSession` both are built on, which :class:`torchrl_elm.Agent` keeps alive between
``learn`` calls.

Everything that can reject the input (config, output folder, logger, env, model) is checked
before the run folder is touched; the loop itself is :class:`~torchrl_elm.training_loop.TrainingLoop`.
:func:`resume` continues an unfinished run from its last checkpoint to the same summary
(timings aside) as a run that was never stopped.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import torch

from torchrl_elm.config import ConfigError, TrainConfig
from torchrl_elm.distributed import gather_objects, join_launch, rank, rank0, world_size
from torchrl_elm.errors import RunFolderError
from torchrl_elm.evaluation import eval_seeds
from torchrl_elm.learners import make_learner, warmup_frames
from torchrl_elm.loggers import check_logger
from torchrl_elm.models import MODELS
from torchrl_elm.pipeline import make_env, make_eval_env
from torchrl_elm.run_folder import RunFolder
from torchrl_elm.stop_signals import stop_requests
from torchrl_elm.training_loop import TrainingLoop, env_seeds


def _check_budget(cfg: TrainConfig, warmup: int) -> None:
    if warmup >= cfg.frames:
        raise ConfigError(
            f"frames={cfg.frames} leaves no frames after the {warmup} warm-up frames "
            "(init_random_frames / encoder_fit_frames): the agent would never be trained"
        )
    batch = max(warmup, cfg.frames_per_batch)
    if cfg.buffer_size < batch:
        raise ConfigError(f"buffer_size={cfg.buffer_size} cannot hold one batch of {batch} transitions "
                          "(the warm-up frames or frames_per_batch)")


def _check_collectors(cfg: TrainConfig, *, resume: bool) -> None:
    """A run with several collectors cannot be resumed: its envs mid-episode lived in the workers."""
    if resume and cfg.collectors > 1:
        raise ConfigError(f"train --resume of a run with collectors={cfg.collectors} is not supported: its "
                          "envs mid-episode lived in the collector workers and no checkpoint holds them, so "
                          "start the run again")


def _check_data_parallel(cfg: TrainConfig, *, resume: bool) -> None:
    """Under ``torchrun``: what is not data-parallel is refused, and every rank must have rank 0's config.

    The check gathers every rank's config (its ``seed`` and ``progress`` aside) and rank 0's
    own verdict on the output folder, so all ranks raise the same ConfigError, none hangs.
    """
    world = world_size()
    if world == 1:
        return
    problem = None
    if resume:
        problem = (f"train --resume of a data-parallel run (world_size={world}) is not supported: a rank's "
                   "replay lives only in its process, so start the run again")
    elif MODELS[cfg.model].gradient:
        problem = f"model {cfg.model!r} (DQN's gradient steps) is not data-parallel: train it in one process"
    elif cfg.loss_mode != "fitted_q":
        problem = f"loss_mode={cfg.loss_mode!r} is not data-parallel: use loss_mode=fitted_q under torchrun"
    elif cfg.frames_per_batch % (cfg.num_envs * cfg.collectors * world):
        problem = (f"frames_per_batch={cfg.frames_per_batch} must be a multiple of num_envs × collectors × "
                   f"world_size = {cfg.num_envs * cfg.collectors * world}: the ranks (and their collectors) "
                   "collect equal shares of each batch")
    elif rank0():
        try:
            RunFolder(cfg.output_dir()).check()
            check_logger(cfg)
        except (ConfigError, RunFolderError, ImportError) as err:
            problem = str(err)
    mine = {k: v for k, v in cfg.to_dict().items() if k not in ("seed", "progress")}
    gathered = gather_objects((mine, problem), "start-up config check")
    reference, problem = gathered[0][0], next((p for _, p in gathered if p is not None), None)
    differing = sorted({k for other, _ in gathered[1:] for k in reference if other.get(k) != reference[k]})
    if differing:
        raise ConfigError(f"the ranks' configs differ in {', '.join(differing)}: every rank of a data-parallel "
                          "run needs rank 0's config (seed aside)")
    if problem is not None:
        raise ConfigError(problem)


class FollowerRun:
    """What a rank other than 0 has for a run folder: nothing is logged, checkpointed or written.

    Args:
        target: the run's ``--out`` (rank 0 writes it).
    """

    logger = None
    resume_payload = None
    finished_summary = None
    resume_dir = None

    def __init__(self, target: Path) -> None:
        self.target = self.path = target

    def checkpoint(self, payload: dict[str, Any]) -> None:
        """Writes nothing (rank 0 checkpoints)."""

    def finish(self, checkpoint: dict[str, Any], summary: dict[str, Any]) -> Path:
        """Writes nothing (rank 0 writes the run folder); the target."""
        return self.target

    def __enter__(self) -> FollowerRun:
        return self

    def __exit__(self, *exc) -> None:
        pass


class TrainingSession:
    """A training run kept alive between its budgets: envs, learner, collector, counters.

    Everything that can reject the input (config, output folder, logger, env, model) is checked
    when it is built, before the run folder is touched. :meth:`train` runs the config's budget (or
    continues the folder's unfinished run, with ``resume``); :meth:`extend` then goes on for more
    frames with the same learner (replay, β or network, ε, frame counter, logs). Each call ends
    with the run folder written (summary, config, checkpoint). :func:`train` and
    :class:`torchrl_elm.Agent` are built on it.

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> cfg = load_config(env="CartPole-v1", model="elm", frames=600, out="/tmp/run", progress=False)
        >>> session = TrainingSession(cfg)  # doctest: +SKIP
        >>> session.train()["frames"], session.extend(500)["frames"]  # doctest: +SKIP
        (600, 1100)
        >>> session.close()  # doctest: +SKIP
    """

    def __init__(self, cfg: TrainConfig, *, resume: bool = False) -> None:
        self.folder = RunFolder(cfg.output_dir())
        self._own_group = join_launch(cfg.dist_timeout_s)
        try:
            _check_data_parallel(cfg, resume=resume)  # first: a rank that failed alone would leave the others waiting
            _check_budget(cfg, warmup_frames(cfg))
            _check_collectors(cfg, resume=resume)
            if rank0():  # the other ranks write nothing
                self.folder.check(resume=resume)
                check_logger(cfg)
        except BaseException:
            self._leave_group()
            raise
        if cfg.threads is not None:
            torch.set_num_threads(cfg.threads)
        seed = env_seeds(cfg, rank())[0]  # each rank its own envs and exploration; the encoder is rank 0's
        torch.manual_seed(seed)
        self.resume, self.started = resume, False
        self.env = make_env(cfg, seed=seed, num_envs=cfg.num_envs)
        try:
            self.learner = make_learner(cfg, self.env)
            self.eval_env = make_eval_env(cfg, eval_seeds(cfg.seed, cfg.eval_episodes)) if rank0() else None
        except BaseException:
            self.env.close()
            self._leave_group()
            raise
        self._run = TrainingLoop(cfg, self.learner, self.env, self.eval_env)

    @property
    def cfg(self) -> TrainConfig:
        """The run's config; its ``frames`` is the budget of the last :meth:`train` / :meth:`extend`."""
        return self._run.cfg

    @property
    def frames(self) -> int:
        """Env frames collected so far."""
        return self._run.frames

    def train(self, frames: int | None = None) -> dict[str, Any]:
        """Runs the config's budget, or ``frames`` (or finishes the folder's unfinished run); the summary."""
        if self.started:
            raise RuntimeError("this session has trained already: extend(frames) goes on")
        if frames is not None:
            if self.resume:
                raise ValueError(f"a resumed run finishes its own budget of {self.cfg.frames} frames, not "
                                 f"frames={frames}: train it without frames, then extend it")
            _check_budget(dataclasses.replace(self.cfg, frames=frames), warmup_frames(self.cfg))
            self._run.set_budget(frames)
        self.started = True
        run = self.folder.open(self.cfg, resume=self.resume) if rank0() else FollowerRun(self.folder.target)
        with run, stop_requests() as stop:
            return self._run.execute(run, stop)

    def extend(self, frames: int) -> dict[str, Any]:
        """Trains ``frames`` more frames (rounded up to whole batches) and rewrites the run folder; the summary."""
        if not self.started:
            raise RuntimeError("this session has not trained yet: call train() first")
        if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
            raise ValueError(f"frames must be a positive int, got {frames!r}")
        self._run.set_budget(self.frames + frames)
        run = self.folder.reopen_finished(self.cfg, step=self.frames) if rank0() else FollowerRun(self.folder.target)
        with run, stop_requests() as stop:
            return self._run.execute(run, stop, more=True)

    def close(self) -> None:
        """Shuts the collector down, closes the envs and leaves the process group it joined."""
        self._run.close()
        self.env.close()
        if self.eval_env is not None:
            self.eval_env.close()
        self._leave_group()

    def _leave_group(self) -> None:
        if self._own_group:
            torch.distributed.destroy_process_group()
            self._own_group = False


def train(cfg: TrainConfig, *, resume: bool = False) -> dict[str, Any]:
    """Trains one agent and writes ``summary.json``, ``config.yaml`` and ``checkpoint.pt``.

    Args:
        cfg: the run's configuration; ``cfg.output_dir()`` is the run folder.
        resume: continue the unfinished run in that folder (its config must equal ``cfg``
            up to ``progress``) instead of starting a new one.

    Returns:
        The summary dict (also written to ``<out>/summary.json``).

    Raises:
        ConfigError, RunFolderError, ValueError, TypeError: bad input, before anything is written.
        TrainingInterrupted: SIGINT / SIGTERM, after checkpointing the run.
        TrainingFailed: a failure after the run started (NumericalFailure when the solve diverged).

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> summary = train(load_config(env="CartPole-v1", model="elm", frames=600,  # doctest: +SKIP
        ...                             out="/tmp/run", progress=False))
    """
    session = TrainingSession(cfg, resume=resume)
    try:
        return session.train()
    finally:
        session.close()


def resume(out: str | Path, *, progress: bool | None = None) -> dict[str, Any]:
    """Continues the unfinished (interrupted or killed) run of run folder ``out`` to its end.

    Args:
        out: the run's ``--out`` folder.
        progress: show the progress bar (default: as the run did).

    Returns:
        The summary, as :func:`train` returns it.

    Raises:
        RunFolderError: when ``out`` has no unfinished run.

    Examples:
        >>> summary = resume("runs/maze")  # doctest: +SKIP
    """
    return train(resume_config(out, progress=progress), resume=True)


def resume_config(out: str | Path, *, progress: bool | None = None) -> TrainConfig:
    """The config of the unfinished run of run folder ``out`` (``progress`` as given, or as the run had it)."""
    cfg = RunFolder(out).saved_config()
    return cfg if progress is None else dataclasses.replace(cfg, progress=progress)
