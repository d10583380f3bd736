"""The training loop: Collector → replay buffer → the learner's update → greedy evaluation.

Reads top to bottom like a CleanRL script, but every piece is a TorchRL object or a
torchrl_elm module, built by :mod:`torchrl_elm.pipeline`; the learner (:mod:`torchrl_elm.learners`)
is the closed-form solve of the ELM models or the gradient steps of the DQN baseline, so both
run the same collector, evaluation schedule, checkpoints and summary. A run works in the staging
folder of :mod:`torchrl_elm.run_folder`, checkpoints there every ``checkpoint_every`` solves and
on SIGINT / SIGTERM (at a batch boundary), and replaces its ``--out`` folder only when it has
finished. :mod:`torchrl_elm.train` builds and owns it.

Data-parallel (``torchrun``, ``world_size`` ranks): the frame counts of the config (``frames``,
``frames_per_batch``, the warm-up, ``buffer_size``, ``eps_frames``, ``eval_interval``) are those of
all ranks together, each rank collecting and holding its ``1 / world_size`` share, so a config
trains the same budget at any world size. Rank 0 alone evaluates (its score, broadcast, drives
every rank's schedule, so all stop together), logs and writes the run folder; at a checkpoint
every rank writes its own shard (its replay, statistics, envs, RNG) into rank 0's staging folder,
and a resume with as many ranks has each rank load its own (:mod:`torchrl_elm.run_folder`).

Several collectors (``collectors`` = K > 1): :mod:`torchrl_elm.collectors` builds TorchRL's
``MultiSyncCollector`` of K worker processes; each batch is their equal shares stacked, so the
frame counter, ε's schedule and the evaluations run as with one collector, and after every update
the new weights and ε reach the workers. Such a run writes no periodic checkpoints and cannot be
resumed (the workers' envs mid-episode live in their processes).
"""

from __future__ import annotations

import dataclasses
import logging
import signal
import time
from typing import Any

import torch
from torchrl.collectors import BaseCollector, Collector

from torchrl_elm.checkpoint import rng_state, set_rng_state
from torchrl_elm.collectors import make_collector, sync_workers
from torchrl_elm.config import TrainConfig
from torchrl_elm.distributed import any_rank, broadcast_object, rank0, world_size
from torchrl_elm.divergence import Diverged
from torchrl_elm.env_specs import env_reward_threshold
from torchrl_elm.episodes import finished_episodes
from torchrl_elm.errors import CollectiveFailed, TrainingFailed, TrainingInterrupted, one_line
from torchrl_elm.eval_schedule import EvalSchedule
from torchrl_elm.evaluation import EvalResult, eval_seeds, evaluate, final_eval_seeds
from torchrl_elm.learners import Learner, warmup_frames
from torchrl_elm.loggers import log_final_metrics, log_metrics, log_video, takes_video
from torchrl_elm.pipeline import DQNAgent, ELMAgent, make_eval_env
from torchrl_elm.recording import record_episode
from torchrl_elm.resume_state import (
    collector_state,
    replay_state,
    restore_collector,
    restore_replay,
)
from torchrl_elm.run_folder import RunFolder
from torchrl_elm.stop_signals import StopRequest
from torchrl_elm.timing import PhaseTimes, Stopwatch

log = logging.getLogger(__name__)


def resolved_threshold(cfg: TrainConfig) -> float | None:
    """``cfg.threshold`` or the env spec's ``reward_threshold``."""
    return cfg.threshold if cfg.threshold is not None else env_reward_threshold(cfg.env)


def _evaluate(agent: ELMAgent | DQNAgent, env, seeds: list[int]) -> EvalResult:
    return evaluate(agent.greedy, env, seeds=seeds, obs_key=agent.obs_key)


class TrainingLoop:
    """One training run's state between the batches of its loop (what a checkpoint saves).

    It outlives one pass of the loop: :meth:`set_budget` raises the frame budget and
    :meth:`execute` with ``more=True`` goes on with the same learner, collector, counters and
    schedule (what :meth:`TrainingSession.extend` does).
    """

    def __init__(self, cfg: TrainConfig, learner: Learner, env, eval_env) -> None:
        self.cfg, self.learner, self.env, self.eval_env = cfg, learner, env, eval_env
        self.run: RunFolder | None = None
        self.stop: StopRequest | None = None
        self.agent = learner.agent
        self.world = world_size()
        self.resumable = cfg.collectors == 1  # a collector worker's envs live in the worker's process
        self.schedule = EvalSchedule(interval=cfg.eval_interval, total_frames=cfg.frames,
                                     threshold=resolved_threshold(cfg), stop_on_solve=cfg.stop_on_solve,
                                     stop_streak=cfg.stop_streak, first=cfg.eval_first)
        self.clock, self.times = Stopwatch(), PhaseTimes()
        self.frames = self.batches = 0
        self.episode_returns: list[float] = []
        self.metrics: dict[str, float] = {}
        self.collector: BaseCollector | None = None
        self.batch_iterator = None  # the collector's, kept from one pass of the loop to the next
        self.checkpoint_frames: int | None = None

    def set_budget(self, frames: int) -> None:
        """Trains up to ``frames`` frames in all (the config and the schedule's end move with it)."""
        self.cfg = dataclasses.replace(self.cfg, frames=frames)
        self.schedule.total_frames = frames

    # ------------------------------------------------------------------ the run, start to end
    def execute(self, run: RunFolder, stop: StopRequest, *, more: bool = False) -> dict[str, Any]:
        """Runs to the budget in ``run`` (a fresh or resumed run; with ``more``, the loop goes on) and finishes it."""
        self.run, self.stop = run, stop
        if more:
            return self._guard_failures(self._more)
        if self.run.finished_summary is not None:  # the run had finished; its replacement of --out was completed
            return self.run.finished_summary
        payload = self.run.resume_payload
        if payload is not None and "summary" in payload:  # stopped while finishing: only the commit is left
            self.run.finish(payload, payload["summary"])
            return payload["summary"]
        return self._guard_failures(self._first, payload)

    def _first(self, payload: dict[str, Any] | None) -> dict[str, Any]:
        if payload is None:
            self._warm_up()
            solved_at_once = self.schedule.due(self.frames) and self._evaluate_and_stop()
        else:
            self._restore(payload)
            solved_at_once = False
        if not solved_at_once:
            self._loop()
        return self._finish()

    def _more(self) -> dict[str, Any]:
        self.clock.start()
        if self.cfg.checkpoint_every and self.resumable:  # a failure in the new budget resumes from here
            self._checkpoint()
        self._loop()
        return self._finish()

    def _guard_failures(self, body, *args) -> dict[str, Any]:
        """``body(*args)``, with a failure turned into TrainingFailed (keeping the last checkpoint)."""
        try:
            return body(*args)
        except (TrainingFailed, TrainingInterrupted, CollectiveFailed):
            raise
        except KeyboardInterrupt:  # a second signal: stop now, keep the last checkpoint
            raise TrainingInterrupted(signal.SIGINT, checkpoint_frames=self.checkpoint_frames,
                                      resume_dir=self._resume_dir()) from None
        except Exception as err:
            raise TrainingFailed(f"training failed at {self.frames} frames: {one_line(err)}", frames=self.frames,
                                 checkpoint_frames=self.checkpoint_frames, resume_dir=self._resume_dir()) from err

    def close(self) -> None:
        """Shuts the collector down (the envs are the session's to close)."""
        if self.collector is not None:
            self.collector.shutdown()
            self.collector = self.batch_iterator = None

    def _resume_dir(self) -> str | None:
        return str(self.run.target) if self.resumable and self.run.resume_dir else None

    def _time_modules(self) -> None:
        for phase, module in self.learner.timed_modules().items():  # their share, inside the phases
            self.times.time_forward(module, phase)

    def _warm_up(self) -> None:
        """Uniform random frames, the learner's warm-up on them (the ELM's encoder fit), the first update.

        An evaluation due by then (``eval_first``) follows at once: a model is judged from its
        first update on, and one that needs a longer warm-up pays for it.
        """
        cfg = self.cfg
        self._time_modules()
        self.clock.start()
        with self.times.phase("warm_up"):
            share = cfg.num_envs * self.world  # this rank's share, in whole steps of its envs
            frames = -(-warmup_frames(cfg) // share) * cfg.num_envs
            collector = Collector(self.env, None, frames_per_batch=frames, total_frames=frames)  # None: random
            batch = next(iter(collector))
            collector.shutdown()
            flat = self._guarded(self.learner.warm_up, batch)
            self.frames = batch.numel() * self.world
            tic = time.perf_counter()
            self._update()
        self._log_update(flat, time.perf_counter() - tic, frames_before=0, envs=cfg.num_envs)
        self.collector = self._collector()

    def _collector(self) -> BaseCollector:
        """An endless collector: the loop stops at the budget, so the collector never closes the env
        and a later budget (:meth:`set_budget`) goes on from the same step."""
        with self.times.untimed():  # seconds.encode: the main process's encoding alone
            collector = make_collector(self.cfg, self.env, self.agent.policy,
                                       frames_per_batch=self.cfg.frames_per_batch // self.world)
        self.batch_iterator = iter(collector)
        return collector

    def _loop(self) -> None:
        cfg, agent = self.cfg, self.agent
        progress = _progress(cfg, self.frames)
        try:
            while self.frames < cfg.frames:
                if any_rank(self.stop.signum is not None, "stop-request check"):
                    if self.resumable:
                        self._checkpoint()
                    raise TrainingInterrupted(self.stop.signum or signal.SIGTERM,
                                              checkpoint_frames=self.checkpoint_frames, resume_dir=self._resume_dir())
                with self.times.phase("collect"):
                    batch = next(self.batch_iterator)
                with self.times.phase("store"):
                    flat = self._guarded(self.learner.store, batch)
                collected = flat.numel() * self.world  # every rank collects as many
                self.frames += collected
                self.batches += 1
                agent.exploration.step(collected)
                tic = time.perf_counter()
                with self.times.phase(self.learner.update_phase):
                    self._update()
                train_metrics = self._log_update(flat, time.perf_counter() - tic,
                                                 frames_before=self.frames - collected,
                                                 envs=cfg.num_envs * cfg.collectors)
                progress.update(collected)
                last = self.episode_returns[-10:]
                progress.set_postfix(ret=sum(last) / len(last) if last else float("nan"),
                                     eps=train_metrics["train/epsilon"])
                if self.schedule.due(self.frames) and self._evaluate_and_stop():
                    break
                if cfg.checkpoint_every and self.resumable and self.batches % cfg.checkpoint_every == 0:
                    self._checkpoint()
        finally:
            progress.close()

    def _log_update(self, flat, update_seconds: float, *, frames_before: int, envs: int) -> dict[str, float]:
        """Logs each episode that finished in ``flat`` (``envs`` envs' steps) at its own frame, then
        the update's metrics, ε and the clock at ``self.frames``."""
        for episode in finished_episodes(flat, frames_before=frames_before, num_envs=envs):
            self.episode_returns.append(episode.ret)
            log_metrics(self.run.logger, {"train/episode_return": episode.ret,
                                          "train/episode_length": episode.length}, episode.frame)
        train_metrics = {f"train/{k}": v for k, v in self.metrics.items()}
        train_metrics["train/epsilon"] = float(self.agent.exploration.eps)
        train_metrics["time/update_seconds"] = update_seconds
        train_metrics["time/train_seconds"] = self.clock.seconds
        train_metrics["time/fps"] = self.frames / self.clock.seconds
        log_metrics(self.run.logger, train_metrics, self.frames)
        return train_metrics

    def _periodic_seeds(self) -> list[int]:
        """This evaluation's seeds: the first evaluation's again, or fresh ones (``eval_fresh_seeds``)."""
        evaluation = self.schedule.evaluations if self.cfg.eval_fresh_seeds else 0
        return eval_seeds(self.cfg.seed, self.cfg.eval_episodes, evaluation=evaluation)

    def _evaluate_and_stop(self) -> bool:
        self.clock.pause()
        tic = time.perf_counter()
        with self.times.phase("eval"):
            score = None
            if rank0():
                result = _evaluate(self.agent, self.eval_env, self._periodic_seeds())
                metrics = {f"eval/{k}": v for k, v in result.as_metrics().items()}
                log_metrics(self.run.logger, {**metrics, "eval/seconds": time.perf_counter() - tic}, self.frames)
                score = result.return_mean
            score = broadcast_object(score, "evaluation score broadcast")  # the ranks wait for rank 0's evaluation
        stop = self.schedule.record(self.frames, seconds=self.clock.seconds, score=score)
        if self.schedule.solve_frames == self.frames:
            log.info("solved at %d frames, %.1f s", self.frames, self.clock.seconds)
        self.clock.start()
        return stop

    def _finish(self) -> dict[str, Any]:
        """Rank 0's final evaluation, summary and run folder; every rank returns rank 0's summary."""
        self.clock.pause()
        summary = self._finish_run_folder() if rank0() else None
        return broadcast_object(summary, "final summary broadcast")

    def _finish_run_folder(self) -> dict[str, Any]:
        cfg, agent = self.cfg, self.agent
        # The periodic evaluations picked the stopping point, so the reported figures come from a
        # final evaluation on held-out seeds (``torchrl-elm eval`` replays the same seeds).
        final_seeds = final_eval_seeds(cfg.seed, cfg.eval_episodes)
        final_env = make_eval_env(cfg, final_seeds)
        try:
            final = _evaluate(agent, final_env, final_seeds)
        finally:
            final_env.close()
        log_final_metrics(self.run.logger, cfg, {f"eval/final_{k}": v for k, v in final.as_metrics().items()},
                          self.frames)
        if takes_video(self.run.logger):
            log_video(self.run.logger, "eval/video", record_episode(cfg, agent, final_seeds[0]), self.frames)
        summary = {
            "env": cfg.env,
            "model": cfg.model,
            "seed": cfg.seed,
            "frames": self.frames,  # of all ranks together
            "frames_per_rank": self.frames // self.world,
            "world_size": self.world,
            "collectors": cfg.collectors,  # per rank
            "num_envs": cfg.num_envs,
            "train_seconds": self.clock.seconds,
            "eval_episodes": cfg.eval_episodes,
            "eval_return_mean": final.return_mean,
            "eval_return_std": final.return_std,
            "eval_success_rate": final.success_rate,
            "threshold": self.schedule.threshold,
            "solve_frames": self.schedule.solve_frames,
            "solve_seconds": self.schedule.solve_seconds,
            "final_td_error_rmse": self.metrics["td_error_rmse"],
            "seconds": self.times.as_dict(),
            "out": str(self.run.target),
        }
        self.run.finish({**self._payload(resume=False), "summary": summary}, summary)
        return summary

    # ------------------------------------------------------------------ numerics
    def _guarded(self, step, *args):
        """``step(*args)``, with a learner's :class:`Diverged` turned into the run's NumericalFailure."""
        try:
            return step(*args)
        except Diverged as err:
            raise self.learner.failure(str(err), frames=self.frames, checkpoint_frames=self.checkpoint_frames,
                                       resume_dir=self._resume_dir()) from err

    def _update(self) -> None:
        self.metrics = self._guarded(self.learner.update)
        sync_workers(self.collector)

    # ------------------------------------------------------------------ checkpoints
    def _checkpoint(self) -> None:
        self.clock.pause()
        with self.times.phase("checkpoint"):
            self.run.checkpoint(self._payload(resume=True))
        self.checkpoint_frames = self.frames
        log.info("checkpoint at %d frames in %s", self.frames, self.run.path)
        self.clock.start()

    def _payload(self, *, resume: bool) -> dict[str, Any]:
        payload: dict[str, Any] = {
            "config": self.cfg.to_dict(),
            **self.learner.state_dict(),
            "frames": self.frames,
            "world_size": self.world,
            "rng": rng_state(),
        }
        if resume:
            payload["resume"] = {
                "learner": self.learner.resume_state(),
                "replay": replay_state(self.learner.buffer),
                "collector": collector_state(self.collector, self.env),
                "batches": self.batches,
                "episode_returns": torch.tensor(self.episode_returns, dtype=torch.float64),
                "metrics": dict(self.metrics),
                "schedule": dataclasses.asdict(self.schedule),
                "train_seconds": self.clock.seconds,
                "seconds": self.times.as_dict(),
            }
        return payload

    def _restore(self, payload: dict[str, Any]) -> None:
        self.learner.load_state_dict(payload)
        state = payload["resume"]
        self.learner.load_resume_state(state.get("learner", {}))
        restore_replay(self.learner.buffer, state["replay"])
        self.frames, self.batches = int(payload["frames"]), int(state["batches"])
        self.episode_returns = state["episode_returns"].tolist()
        self.metrics = dict(state["metrics"])
        self.schedule = EvalSchedule(**state["schedule"])
        self.clock.elapsed = float(state["train_seconds"])
        self.times = PhaseTimes(state["seconds"])
        self._time_modules()
        self.collector = self._collector()
        restore_collector(self.collector, self.env, state["collector"])
        set_rng_state(payload["rng"])  # last: building the pieces above drew random numbers
        self.checkpoint_frames = self.frames
        log.info("resuming at %d frames from %s", self.frames, self.run.path)
        self.clock.start()


def _progress(cfg: TrainConfig, initial: int):
    from tqdm.auto import tqdm

    return tqdm(total=cfg.frames, initial=initial, disable=not (cfg.progress and rank0()), unit="frame",
                dynamic_ncols=True)
