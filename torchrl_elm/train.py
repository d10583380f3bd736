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
from torchrl_elm.evaluation import eval_seeds
from torchrl_elm.learners import make_learner, warmup_frames
from torchrl_elm.loggers import check_logger
from torchrl_elm.pipeline import make_env, make_eval_env
from torchrl_elm.run_folder import RunFolder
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
        _check_budget(cfg, warmup_frames(cfg))
        self.folder = RunFolder(cfg.output_dir())
        self.folder.check(resume=resume)
        check_logger(cfg)
        if cfg.threads is not None:
            torch.set_num_threads(cfg.threads)
        torch.manual_seed(cfg.seed)
        self.resume, self.started = resume, False
        self.env = make_env(cfg, seed=cfg.seed, num_envs=cfg.num_envs)
        try:
            self.learner = make_learner(cfg, self.env)
            self.eval_env = make_eval_env(cfg, eval_seeds(cfg.seed, cfg.eval_episodes))
        except BaseException:
            self.env.close()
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
        with self.folder.open(self.cfg, resume=self.resume) as run, stop_requests() as stop:
            return self._run.execute(run, stop)

    def extend(self, frames: int) -> dict[str, Any]:
        """Trains ``frames`` more frames (rounded up to whole batches) and rewrites the run folder; the summary."""
        if not self.started:
            raise RuntimeError("this session has not trained yet: call train() first")
        if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
            raise ValueError(f"frames must be a positive int, got {frames!r}")
        self._run.set_budget(self.frames + frames)
        with self.folder.reopen_finished(self.cfg, step=self.frames) as run, stop_requests() as stop:
            return self._run.execute(run, stop, more=True)

    def close(self) -> None:
        """Shuts the collector down and closes the envs."""
        self._run.close()
        self.env.close()
        self.eval_env.close()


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
