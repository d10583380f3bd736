"""Greedy evaluation of a policy on seeds disjoint from training."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import torch
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import (
    Compose,
    EnvBase,
    ExplorationType,
    TransformedEnv,
    VecGymEnvTransform,
    set_exploration_type,
)

EVAL_SEED_OFFSET = 1_000_000
"""Evaluation seeds are ``EVAL_SEED_OFFSET + 1000 * train_seed + episode``: never a training seed."""


FINAL_SEED_OFFSET = 2_000_000
"""Final (held-out) evaluation seeds are ``FINAL_SEED_OFFSET + 1000 * train_seed + episode``."""


FRESH_EVAL_SEED_OFFSET = 3_000_000
"""With ``eval_fresh_seeds``, evaluation ``k`` ≥ 1 of a run plays seeds from
``FRESH_EVAL_SEED_OFFSET + FRESH_SEEDS_PER_RUN * train_seed + k * episodes``: for training seeds
below 1,000 (as with the offsets above) never a training env's seed, another evaluation's or the
final one's."""

FRESH_SEEDS_PER_RUN = 1_000_000
"""How many fresh evaluation seeds one training seed owns (its evaluations × episodes)."""


def eval_seeds(train_seed: int, episodes: int, evaluation: int = 0) -> list[int]:
    """The seeds of a run's periodic evaluation number ``evaluation`` (0 for the first one).

    Evaluation 0's set is what every evaluation replays by default; ``eval_fresh_seeds`` runs play
    set ``k`` at their evaluation ``k``, so no two evaluations share a start and
    ``stop_streak`` consecutive passes are independent tests.

    Examples:
        >>> eval_seeds(0, 3), eval_seeds(0, 3, evaluation=2)
        ([1000000, 1000001, 1000002], [3000006, 3000007, 3000008])
    """
    if evaluation == 0:
        return [EVAL_SEED_OFFSET + 1000 * train_seed + i for i in range(episodes)]
    if evaluation < 0 or (evaluation + 1) * episodes > FRESH_SEEDS_PER_RUN:
        raise ValueError(f"evaluation must be in [0, {FRESH_SEEDS_PER_RUN // episodes}) for {episodes} episodes, "
                         f"got {evaluation!r}")
    first = FRESH_EVAL_SEED_OFFSET + FRESH_SEEDS_PER_RUN * train_seed + evaluation * episodes
    return list(range(first, first + episodes))


def final_eval_seeds(train_seed: int, episodes: int) -> list[int]:
    """The seeds of a run's final evaluation: held out, never used to decide anything in training.

    Examples:
        >>> set(final_eval_seeds(0, 20)) & set(eval_seeds(0, 20))
        set()
    """
    return [FINAL_SEED_OFFSET + 1000 * train_seed + i for i in range(episodes)]


@dataclass
class EvalResult:
    """Per-episode returns, lengths and (where the env reports it) success of a greedy evaluation."""

    returns: list[float]
    lengths: list[int]
    successes: list[bool] | None
    frames: list[np.ndarray] = field(default_factory=list, repr=False)

    @property
    def return_mean(self) -> float:
        return float(np.mean(self.returns))

    @property
    def return_std(self) -> float:
        return float(np.std(self.returns))

    @property
    def success_rate(self) -> float | None:
        return None if self.successes is None else float(np.mean(self.successes))

    def as_metrics(self) -> dict[str, float]:
        metrics = {"return_mean": self.return_mean, "return_std": self.return_std,
                   "episode_length": float(np.mean(self.lengths))}
        if self.successes is not None:
            metrics["success_rate"] = self.success_rate
        return metrics


def _frame(image: torch.Tensor) -> np.ndarray:
    """A (C, H, W) float or (H, W, C) uint8 observation as an (H, W, 3) uint8 picture."""
    if image.dtype != torch.uint8:
        image = (image.clamp(0, 1) * 255).round().to(torch.uint8)
    if image.shape[0] in (1, 3) and image.ndim == 3 and image.shape[-1] not in (1, 3):
        image = image.permute(1, 2, 0)
    image = image[..., -3:] if image.shape[-1] >= 3 else image[..., -1:].expand(*image.shape[:-1], 3)
    return image.cpu().numpy()


def evaluate(
    policy: TensorDictModuleBase,
    env: EnvBase,
    *,
    seeds: list[int],
    obs_key: str | None = None,
    record_first: bool = False,
    max_steps: int = 100_000,
) -> EvalResult:
    """Runs one deterministic episode per seed and collects returns and success.

    A single env plays the episodes one after the other, re-seeded for each. A batched env of
    ``len(seeds)`` envs (:func:`torchrl_elm.pipeline.make_env` with ``num_envs``) plays them all
    at once: seeded with ``seeds[0]``, its env ``i`` plays the episode of seed ``seeds[0] + i``
    (the seeds must be consecutive), and each env's first episode is the one counted.

    Args:
        policy: the greedy actor (exploration modules are switched off by
            ``ExplorationType.DETERMINISTIC``).
        env: a TorchRL env, unbatched or with batch size ``(len(seeds),)``.
        seeds: one seed per episode.
        obs_key: the image key to record when ``record_first`` is set.
        record_first: keep the observations of the first episode as video frames.
        max_steps: safety cap on episode length (the env's own time limit normally ends it).
    """
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        if env.batch_size:
            episodes = _batched_episodes(policy, env, seeds, max_steps)
        else:
            episodes = []
            for seed in seeds:
                env.set_seed(seed)
                episodes.append(env.rollout(max_steps, policy, break_when_any_done=True, auto_cast_to_device=True))
    returns = [float(td["next", "reward"].sum()) for td in episodes]
    lengths = [int(td.shape[-1]) for td in episodes]
    successes = None
    if all(td.get(("next", "is_success"), None) is not None for td in episodes):
        successes = [bool(td["next", "is_success"][-1]) for td in episodes]
    frames: list[np.ndarray] = []
    if record_first and obs_key is not None:
        first = episodes[0]
        frames = [_frame(img) for img in first[obs_key]] + [_frame(first["next", obs_key][-1])]
    if not all(math.isfinite(r) for r in returns):
        raise ValueError(f"evaluation produced non-finite returns: {returns}")
    return EvalResult(returns, lengths, successes, frames)


def _batched_episodes(policy: TensorDictModuleBase, env: EnvBase, seeds: list[int], max_steps: int) -> list:
    """Each env's first episode of one rollout of a batched env, as ``(T_i,)`` tensordicts."""
    if tuple(env.batch_size) != (len(seeds),):
        raise ValueError(f"a batched evaluation env needs batch size ({len(seeds)},), got {tuple(env.batch_size)}")
    if seeds != list(range(seeds[0], seeds[0] + len(seeds))):
        raise ValueError(f"a batched evaluation needs consecutive seeds, got {seeds}")
    env.set_seed(seeds[0])
    _forget_auto_resets(env)
    td = env.rollout(max_steps, policy, break_when_any_done=False, break_when_all_done=True,
                     auto_cast_to_device=True)
    done = td["next", "done"].reshape(len(seeds), -1)
    ends = done.to(torch.uint8).argmax(-1)  # the first done of each env (its last step if none)
    ends = torch.where(done.any(-1), ends, done.shape[-1] - 1)
    return [td[i, : int(end) + 1] for i, end in enumerate(ends)]


def _forget_auto_resets(env: EnvBase) -> None:
    """Makes the next reset of a Gymnasium vector env a fresh one.

    TorchRL's ``VecGymEnvTransform`` keeps the done mask and the auto-reset observations of the
    last step, and a later plain reset writes them over the reset's own observations: without
    this, an evaluation's envs that ended at the last evaluation's final step would start from
    the episodes after their seeded ones. The transform has no public way to forget them.
    """
    if not isinstance(env, TransformedEnv):
        return
    transforms = list(env.transform) if isinstance(env.transform, Compose) else [env.transform]
    for transform in transforms:
        if isinstance(transform, VecGymEnvTransform):
            transform._memo.clear()
