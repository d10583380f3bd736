"""The training loop: Collector → replay buffer → LstsqQLoss.solve_ → greedy evaluation.

Reads top to bottom like a CleanRL script, but every piece is a TorchRL object or a
torchrl_elm module, built by :mod:`torchrl_elm.pipeline`.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import torch
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_elm.checkpoint import rng_state
from torchrl_elm.config import ConfigError, TrainConfig
from torchrl_elm.eval_schedule import EvalSchedule
from torchrl_elm.evaluation import EvalResult, eval_seeds, evaluate, final_eval_seeds
from torchrl_elm.gram_replay import GramTrackedReplay
from torchrl_elm.loggers import log_metrics, log_video
from torchrl_elm.pipeline import Agent, env_reward_threshold, make_agent, make_env, make_eval_env
from torchrl_elm.run_folder import RunFolder
from torchrl_elm.timing import PhaseTimes, Stopwatch

log = logging.getLogger(__name__)


def resolved_threshold(cfg: TrainConfig) -> float | None:
    """``cfg.threshold`` or the env spec's ``reward_threshold``."""
    return cfg.threshold if cfg.threshold is not None else env_reward_threshold(cfg.env)


def _check_budget(cfg: TrainConfig, warmup: int) -> None:
    if warmup >= cfg.frames:
        raise ConfigError(
            f"frames={cfg.frames} leaves no frames after the {warmup} warm-up frames "
            "(init_random_frames / encoder_fit_frames): the agent would never be trained"
        )


def warmup_frames(cfg: TrainConfig) -> int:
    """Random frames before the first solve: enough for the encoder fit, a multiple of ``num_envs``."""
    frames = max(cfg.init_random_frames, cfg.encoder_fit_frames, 1)
    return -(-frames // cfg.num_envs) * cfg.num_envs


def _evaluate(agent: Agent, env, seeds: list[int], record: bool = False) -> EvalResult:
    return evaluate(agent.greedy, env, seeds=seeds, obs_key=agent.obs_key, record_first=record)


class _Replay:
    """The feature replay: Gram-tracked for fitted-Q over the whole buffer, plain otherwise."""

    def __init__(self, cfg: TrainConfig, agent: Agent) -> None:
        self.cfg, self.loss = cfg, agent.loss
        self.tracked = cfg.loss_mode == "fitted_q" and cfg.solve_sample_size is None
        if self.tracked:
            self.store = GramTrackedReplay(agent.loss, capacity=cfg.buffer_size)
        else:
            self.store = TensorDictReplayBuffer(storage=LazyTensorStorage(cfg.buffer_size))

    def extend(self, batch) -> None:
        self.store.extend(batch)

    def solve(self):
        if self.tracked:
            return self.loss.solve_(self.store.contents(), gram_kept=True)
        n = self.cfg.solve_sample_size
        return self.loss.solve_(self.store[:] if n is None or n >= len(self.store) else self.store.sample(n))


def _encoded(agent: Agent, batch):
    """``batch`` (``(num_envs, T)`` or ``(T,)``) with features cached, pixels dropped, flattened."""
    agent.loss.cache_features_(batch)
    return batch.exclude(agent.obs_key, ("next", agent.obs_key)).reshape(-1)


def _warm_up(cfg: TrainConfig, agent: Agent, env, replay: _Replay) -> int:
    """Uniform random frames, then the unsupervised encoder fit (no gradients), stored as features.

    The encoder is frozen from then on, so each transition is encoded once, as it is stored:
    the replay holds features instead of pixels, and solves never re-run the encoder.
    """
    frames = warmup_frames(cfg)
    collector = Collector(env, None, frames_per_batch=frames, total_frames=frames)  # None: random policy
    batch = next(iter(collector))
    collector.shutdown()
    obs = batch[agent.obs_key]
    agent.encoder.fit_(obs.reshape(-1, *obs.shape[batch.ndim:]))
    replay.extend(_encoded(agent, batch))
    return batch.numel()


def train(cfg: TrainConfig) -> dict[str, Any]:
    """Trains one agent and writes ``summary.json``, ``config.yaml`` and ``checkpoint.pt``.

    Returns the summary dict (also written to ``<out>/summary.json``).

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> summary = train(load_config(env="CartPole-v1", model="elm", frames=600,  # doctest: +SKIP
        ...                             out="/tmp/run", progress=False))
    """
    _check_budget(cfg, warmup_frames(cfg))
    if cfg.threads is not None:
        torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    env = make_env(cfg, seed=cfg.seed, num_envs=cfg.num_envs)
    agent = make_agent(cfg, env)
    periodic_seeds = eval_seeds(cfg.seed, cfg.eval_episodes)
    eval_env = make_eval_env(cfg, periodic_seeds)
    run = RunFolder(cfg)  # after everything that can reject the config
    replay = _Replay(cfg, agent)
    schedule = EvalSchedule(interval=cfg.eval_interval, total_frames=cfg.frames, threshold=resolved_threshold(cfg),
                            stop_on_solve=cfg.stop_on_solve, stop_streak=cfg.stop_streak)

    clock, times = Stopwatch(), PhaseTimes()
    times.time_forward(agent.encoder, "encode")  # the encoder's share, inside the phases below
    clock.start()
    with times.phase("warm_up"):
        frames = _warm_up(cfg, agent, env, replay)
        metrics = replay.solve()
    episode_returns: list[float] = []
    progress = _progress(cfg, frames)
    collector = Collector(env, agent.policy, frames_per_batch=cfg.frames_per_batch,
                          total_frames=cfg.frames - frames, auto_register_policy_transforms=True)
    batches = iter(collector)
    while True:
        with times.phase("collect"):
            batch = next(batches, None)
        if batch is None:
            break
        with times.phase("store"):
            flat = _encoded(agent, batch)
            replay.extend(flat)
        frames += flat.numel()
        agent.exploration.step(flat.numel())
        done = flat["next", "done"].squeeze(-1)
        episode_returns += flat["next", "episode_reward"][done].squeeze(-1).tolist()
        tic = time.perf_counter()
        with times.phase("solve"):
            metrics = replay.solve()
        train_metrics = {f"train/{k}": float(v) for k, v in metrics.items()}
        train_metrics["train/epsilon"] = float(agent.exploration.eps)
        train_metrics["time/update_seconds"] = time.perf_counter() - tic
        train_metrics["time/train_seconds"] = clock.seconds
        train_metrics["time/fps"] = frames / clock.seconds
        if episode_returns:
            train_metrics["train/episode_return"] = sum(episode_returns[-10:]) / len(episode_returns[-10:])
        log_metrics(run.logger, train_metrics, frames)
        progress.update(flat.numel())
        progress.set_postfix(ret=train_metrics.get("train/episode_return", float("nan")),
                             eps=train_metrics["train/epsilon"])
        if schedule.due(frames):
            clock.pause()
            with times.phase("eval"):
                result = _evaluate(agent, eval_env, periodic_seeds)
            log_metrics(run.logger, {f"eval/{k}": v for k, v in result.as_metrics().items()}, frames)
            stop = schedule.record(frames, seconds=clock.seconds, score=result.return_mean)
            if schedule.solve_frames == frames:
                log.info("solved at %d frames, %.1f s", frames, clock.seconds)
            clock.start()
            if stop:
                break
    collector.shutdown()
    progress.close()
    clock.pause()

    # The periodic evaluations picked the stopping point, so the reported figures come from a
    # final evaluation on held-out seeds (``torchrl-elm eval`` replays the same seeds).
    final_seeds = final_eval_seeds(cfg.seed, cfg.eval_episodes)
    final_env = make_eval_env(cfg, final_seeds)
    final = _evaluate(agent, final_env, final_seeds, record=True)
    log_metrics(run.logger, {f"eval/final_{k}": v for k, v in final.as_metrics().items()}, frames)
    log_video(run.logger, "eval/video", final.frames, frames)
    summary = {
        "env": cfg.env,
        "model": cfg.model,
        "seed": cfg.seed,
        "frames": frames,
        "num_envs": cfg.num_envs,
        "train_seconds": clock.seconds,
        "eval_episodes": cfg.eval_episodes,
        "eval_return_mean": final.return_mean,
        "eval_return_std": final.return_std,
        "eval_success_rate": final.success_rate,
        "threshold": schedule.threshold,
        "solve_frames": schedule.solve_frames,
        "solve_seconds": schedule.solve_seconds,
        "final_td_error_rmse": float(metrics["td_error_rmse"]),
        "seconds": times.as_dict(),
        "out": str(run.path),
    }
    run.finish({
        "config": cfg.to_dict(),
        "loss": agent.loss.state_dict(),
        "exploration": agent.exploration.state_dict(),
        "frames": frames,
        "rng": rng_state(),
        "summary": summary,
    }, summary)
    for e in (env, eval_env, final_env):
        e.close()
    return summary


def _progress(cfg: TrainConfig, initial: int):
    from tqdm.auto import tqdm

    return tqdm(total=cfg.frames, initial=initial, disable=not cfg.progress, unit="frame", dynamic_ncols=True)
