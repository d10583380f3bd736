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

from torchrl_elm.checkpoint import load_checkpoint
from torchrl_elm.collectors import env_seeds
from torchrl_elm.config import ConfigError, TrainConfig
from torchrl_elm.distributed import (
    broadcast_object,
    gather_objects,
    join_launch,
    rank,
    rank0,
    world_size,
)
from torchrl_elm.errors import RunFolderError
from torchrl_elm.evaluation import eval_seeds
from torchrl_elm.learners import make_learner, warmup_frames
from torchrl_elm.loggers import check_logger
from torchrl_elm.models import MODELS
from torchrl_elm.pipeline import make_env, make_eval_env
from torchrl_elm.run_folder import RunFolder, save_shard
from torchrl_elm.stop_signals import stop_requests
from torchrl_elm.training_loop import TrainingLoop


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


def _resumed_world_problem(cfg: TrainConfig) -> str | None:
    """Why the run in ``cfg``'s folder cannot resume with this world size (each rank's replay is in
    its own shard), or None."""
    out = cfg.output_dir()
    recorded = (RunFolder(out).manifest() or {"world_size": 1})["world_size"]
    if recorded == world_size():
        return None
    launch = "one process" if recorded == 1 else f"torchrun --nproc-per-node {recorded}"
    return f"the unfinished run in {str(out)!r} has world_size={recorded}, not {world_size()}: resume it with {launch}"


def _check_data_parallel(cfg: TrainConfig, *, resume: bool) -> None:
    """Under ``torchrun``: what is not data-parallel is refused, and every rank must have rank 0's config.

    The check gathers every rank's config (its ``seed`` and ``progress`` aside) and rank 0's
    own verdict on the output folder (with ``resume``, first on its world size), so all ranks
    raise the same ConfigError, none hangs. A resume in one process is refused a data-parallel
    run's folder too.
    """
    problem = _resumed_world_problem(cfg) if resume and rank0() else None
    if world_size() == 1:
        if problem is not None:
            raise ConfigError(problem)
        return
    if problem is None:
        problem = _data_parallel_problem(cfg, resume=resume)
    mine = {k: v for k, v in cfg.to_dict().items() if k not in ("seed", "progress")}
    gathered = gather_objects((mine, problem), "start-up config check")
    reference, problem = gathered[0][0], next((p for _, p in gathered if p is not None), None)
    differing = sorted({k for other, _ in gathered[1:] for k in reference if other.get(k) != reference[k]})
    if differing:
        raise ConfigError(f"the ranks' configs differ in {', '.join(differing)}: every rank of a data-parallel "
                          "run needs rank 0's config (seed aside)")
    if problem is not None:
        raise ConfigError(problem)


def _data_parallel_problem(cfg: TrainConfig, *, resume: bool) -> str | None:
    """Why ``cfg`` cannot train data-parallel (rank 0 also checks the output folder), or None."""
    world = world_size()
    if MODELS[cfg.model].gradient:
        return f"model {cfg.model!r} (DQN's gradient steps) is not data-parallel: train it in one process"
    if cfg.loss_mode != "fitted_q":
        return f"loss_mode={cfg.loss_mode!r} is not data-parallel: use loss_mode=fitted_q under torchrun"
    if cfg.frames_per_batch % (cfg.num_envs * cfg.collectors * world):
        return (f"frames_per_batch={cfg.frames_per_batch} must be a multiple of num_envs × collectors × "
                f"world_size = {cfg.num_envs * cfg.collectors * world}: the ranks (and their collectors) "
                "collect equal shares of each batch")
    if rank0():
        try:
            RunFolder(cfg.output_dir()).check(resume=resume)
            check_logger(cfg)
        except (ConfigError, RunFolderError, ImportError) as err:
            return str(err)
    return None


class FollowerRun:
    """What a rank other than 0 has of the run folder: its checkpoint shards, in rank 0's staging
    folder; rank 0 logs and writes everything else.

    Args:
        folder: the run folder (rank 0's; on a filesystem the ranks share).
    """

    logger = None

    def __init__(self, folder: RunFolder) -> None:
        self.folder, self.target, self.path = folder, folder.target, folder.path
        self.resume_payload: dict[str, Any] | None = None
        self.finished_summary: dict[str, Any] | None = None

    @property
    def resume_dir(self) -> str | None:
        """The unfinished run's folder, where it exists."""
        return self.folder.resume_dir

    def follow(self, summary: dict[str, Any] | None, frames: int | None) -> None:
        """Resumes where rank 0 does: its finished run's ``summary``, or this rank's shard at ``frames``."""
        self.finished_summary = summary
        if summary is None and frames is not None:
            self.resume_payload = load_checkpoint(self.folder.shard(rank(), frames))

    def checkpoint(self, payload: dict[str, Any]) -> None:
        """Writes this rank's shard (:func:`~torchrl_elm.run_folder.save_shard`)."""
        save_shard(self.folder, payload)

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
            if world_size() == 1:  # under torchrun rank 0 checked both in _check_data_parallel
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
        run = self.folder.open(self.cfg, resume=self.resume) if rank0() else FollowerRun(self.folder)
        with run, stop_requests() as stop:
            if self.resume:
                _share_resume_point(run)
            return self._run.execute(run, stop)

    def extend(self, frames: int) -> dict[str, Any]:
        """Trains ``frames`` more frames (rounded up to whole batches) and rewrites the run folder; the summary."""
        if not self.started:
            raise RuntimeError("this session has not trained yet: call train() first")
        if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
            raise ValueError(f"frames must be a positive int, got {frames!r}")
        self._run.set_budget(self.frames + frames)
        run = self.folder.reopen_finished(self.cfg, step=self.frames) if rank0() else FollowerRun(self.folder)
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


def _share_resume_point(run: RunFolder | FollowerRun) -> None:
    """Rank 0's resume point on every rank: where its run folder had finished, that summary, else
    the frames of the checkpoint it resumes from, whose shards the other ranks load."""
    if world_size() == 1:
        return
    point = None
    if rank0():
        payload = run.resume_payload or {}
        point = (run.finished_summary or payload.get("summary"), payload.get("frames"))
    summary, frames = broadcast_object(point, "resume-point broadcast")
    if not rank0():
        run.follow(summary, frames)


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
