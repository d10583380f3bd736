"""The training loop: Collector → replay buffer → LstsqQLoss.solve_ → greedy evaluation.

Reads top to bottom like a CleanRL script, but every piece is a TorchRL object or a
torchrl_elm module, built by :mod:`torchrl_elm.pipeline`.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass, field
from typing import Any

import torch
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_elm.checkpoint import rng_state, save_checkpoint
from torchrl_elm.config import ConfigError, TrainConfig, save_config
from torchrl_elm.evaluation import EvalResult, eval_seeds, evaluate, final_eval_seeds
from torchrl_elm.loggers import close_logger, log_metrics, log_video, make_logger
from torchrl_elm.pipeline import Agent, env_reward_threshold, make_agent, make_env

log = logging.getLogger(__name__)



@dataclass
class Stopwatch:
    """Training wall time that can be paused (evaluation episodes are not training time)."""

    elapsed: float = 0.0
    _start: float | None = field(default=None, repr=False)

    def start(self) -> None:
        self._start = time.perf_counter()

    def pause(self) -> None:
        if self._start is not None:
            self.elapsed += time.perf_counter() - self._start
            self._start = None

    @property
    def seconds(self) -> float:
        running = 0.0 if self._start is None else time.perf_counter() - self._start
        return self.elapsed + running


def resolved_threshold(cfg: TrainConfig) -> float | None:
    """``cfg.threshold`` or the env spec's ``reward_threshold``."""
    return cfg.threshold if cfg.threshold is not None else env_reward_threshold(cfg.env)


def _check_budget(cfg: TrainConfig, warmup: int) -> None:
    if warmup >= cfg.frames:
        raise ConfigError(
            f"frames={cfg.frames} leaves no frames after the {warmup} warm-up frames "
            "(init_random_frames / encoder_fit_frames): the agent would never be trained"
        )


def _solve_data(rb: TensorDictReplayBuffer, cfg: TrainConfig):
    if cfg.solve_sample_size is None or cfg.solve_sample_size >= len(rb):
        return rb[:]
    return rb.sample(cfg.solve_sample_size)


def _encoded(agent: Agent, batch):
    """``batch`` with its features cached (``LstsqQLoss.cache_features_``) and pixels dropped."""
    agent.loss.cache_features_(batch)
    return batch.exclude(agent.obs_key, ("next", agent.obs_key))


def _evaluate(agent: Agent, env, seeds: list[int], record: bool = False) -> EvalResult:
    return evaluate(agent.greedy, env, seeds=seeds, obs_key=agent.obs_key, record_first=record)


def train(cfg: TrainConfig) -> dict[str, Any]:
    """Trains one agent and writes ``summary.json``, ``config.yaml`` and ``checkpoint.pt``.

    Returns the summary dict (also written to ``<out>/summary.json``).

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> summary = train(load_config(env="CartPole-v1", model="elm", frames=600,  # doctest: +SKIP
        ...                             out="/tmp/run", progress=False))
    """
    out = cfg.output_dir()
    out.mkdir(parents=True, exist_ok=True)
    save_config(cfg, out / "config.yaml")
    if cfg.threads is not None:
        torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    threshold = resolved_threshold(cfg)
    env = make_env(cfg, seed=cfg.seed)
    eval_env = make_env(cfg, seed=eval_seeds(cfg.seed, 1)[0])
    agent = make_agent(cfg, env)
    logger = make_logger(cfg, out)
    rb = TensorDictReplayBuffer(storage=LazyTensorStorage(cfg.buffer_size), batch_size=cfg.frames_per_batch)
    warmup = max(cfg.init_random_frames, cfg.encoder_fit_frames, 1)
    _check_budget(cfg, warmup)

    clock = Stopwatch()
    clock.start()
    # Uniform random warm-up frames, then the unsupervised encoder fit (H-ELM autoencoders,
    # input standardisation; no gradients) before the collector first calls the policy.
    # The encoder is frozen from then on, so each transition is encoded once, as it is stored:
    # the buffer holds features instead of pixels, and solves never re-run the encoder.
    warm_up = Collector(env, None, frames_per_batch=warmup, total_frames=warmup)  # None: random policy
    first = next(iter(warm_up)).reshape(-1)
    warm_up.shutdown()
    frames = warmup
    agent.encoder.fit_(first[agent.obs_key])
    rb.extend(_encoded(agent, first))
    metrics = agent.loss.solve_(_solve_data(rb, cfg))

    solve_frames = solve_seconds = None
    streak = 0  # consecutive evaluations at or above the threshold
    next_eval = cfg.eval_interval
    episode_returns: list[float] = []
    progress = _progress(cfg, frames)
    collector = Collector(env, agent.policy, frames_per_batch=cfg.frames_per_batch,
                          total_frames=cfg.frames - frames, auto_register_policy_transforms=True)
    for batch in collector:
        flat = batch.reshape(-1)
        rb.extend(_encoded(agent, flat))
        frames += flat.numel()
        agent.exploration.step(flat.numel())
        done = flat["next", "done"].squeeze(-1)
        episode_returns += flat["next", "episode_reward"][done].squeeze(-1).tolist()
        tic = time.perf_counter()
        metrics = agent.loss.solve_(_solve_data(rb, cfg))
        train_metrics = {f"train/{k}": float(v) for k, v in metrics.items()}
        train_metrics["train/epsilon"] = float(agent.exploration.eps)
        train_metrics["time/update_seconds"] = time.perf_counter() - tic
        train_metrics["time/train_seconds"] = clock.seconds
        if episode_returns:
            train_metrics["train/episode_return"] = sum(episode_returns[-10:]) / len(episode_returns[-10:])
        log_metrics(logger, train_metrics, frames)
        progress.update(flat.numel())
        progress.set_postfix(ret=train_metrics.get("train/episode_return", float("nan")),
                             eps=train_metrics["train/epsilon"])
        if frames >= next_eval or frames >= cfg.frames:
            next_eval += cfg.eval_interval
            clock.pause()
            result = _evaluate(agent, eval_env, eval_seeds(cfg.seed, cfg.eval_episodes))
            log_metrics(logger, {f"eval/{k}": v for k, v in result.as_metrics().items()}, frames)
            solved = threshold is not None and result.return_mean >= threshold
            streak = streak + 1 if solved else 0
            if solved and solve_frames is None:
                solve_frames, solve_seconds = frames, clock.seconds
                log.info("solved at %d frames, %.1f s", frames, clock.seconds)
            clock.start()
            if cfg.stop_on_solve and streak >= cfg.stop_streak:
                break
    collector.shutdown()
    progress.close()
    clock.pause()

    # The periodic evaluations picked the stopping point, so the reported figures come from a
    # final evaluation on held-out seeds (``torchrl-elm eval`` replays the same seeds).
    final = _evaluate(agent, eval_env, final_eval_seeds(cfg.seed, cfg.eval_episodes), record=True)
    log_metrics(logger, {f"eval/final_{k}": v for k, v in final.as_metrics().items()}, frames)
    log_video(logger, "eval/video", final.frames, frames)
    summary = {
        "env": cfg.env,
        "model": cfg.model,
        "seed": cfg.seed,
        "frames": frames,
        "train_seconds": clock.seconds,
        "eval_episodes": cfg.eval_episodes,
        "eval_return_mean": final.return_mean,
        "eval_return_std": final.return_std,
        "eval_success_rate": final.success_rate,
        "threshold": threshold,
        "solve_frames": solve_frames,
        "solve_seconds": solve_seconds,
        "final_td_error_rmse": None if metrics is None else float(metrics["td_error_rmse"]),
        "out": str(out),
    }
    save_checkpoint(out, {
        "config": cfg.to_dict(),
        "loss": agent.loss.state_dict(),
        "exploration": agent.exploration.state_dict(),
        "frames": frames,
        "rng": rng_state(),
        "summary": summary,
    })
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    close_logger(logger)
    env.close()
    eval_env.close()
    return summary


def _progress(cfg: TrainConfig, initial: int):
    from tqdm.auto import tqdm

    return tqdm(total=cfg.frames, initial=initial, disable=not cfg.progress, unit="frame", dynamic_ncols=True)
