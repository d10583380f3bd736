"""The episodes that finished in a collected batch, each at the frame count where it ended."""

from __future__ import annotations

from dataclasses import dataclass

from tensordict import TensorDictBase


@dataclass(frozen=True)
class FinishedEpisode:
    """One finished training episode: its undiscounted return, its length and the run's frame count at its end."""

    ret: float
    length: int
    frame: int


def finished_episodes(flat: TensorDictBase, *, frames_before: int, num_envs: int = 1) -> list[FinishedEpisode]:
    """The episodes that end in ``flat``, in the order they ended.

    ``flat`` is a collected batch of ``num_envs`` envs stepped together, flattened env-major
    (``(num_envs, T)`` reshaped to ``(num_envs · T,)``, as the learners store it), carrying
    ``RewardSum``'s ``("next", "episode_reward")`` and ``StepCounter``'s ``("next", "step_count")``.
    Step ``t`` of the batch ends at frame ``frames_before + (t + 1) · num_envs``; episodes that end
    at the same step are ordered by env.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> done = torch.tensor([False, True, False, True, True, False])[:, None]
        >>> flat = TensorDict({"next": {"done": done, "episode_reward": torch.arange(6.0)[:, None],
        ...                             "step_count": torch.arange(6)[:, None] + 1}}, batch_size=[6])
        >>> [(e.ret, e.length, e.frame) for e in finished_episodes(flat, frames_before=100, num_envs=2)]
        [(3.0, 4, 102), (1.0, 2, 104), (4.0, 5, 104)]
    """
    done = flat["next", "done"].reshape(-1)
    steps = flat.numel() // num_envs
    rets = flat["next", "episode_reward"].reshape(-1)
    lengths = flat["next", "step_count"].reshape(-1)
    ends = [(frames_before + (i % steps + 1) * num_envs, i // steps, i) for i in done.nonzero().flatten().tolist()]
    return [FinishedEpisode(float(rets[i]), int(lengths[i]), frame) for frame, _, i in sorted(ends)]
