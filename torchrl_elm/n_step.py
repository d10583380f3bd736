"""n-step returns for the replay: TorchRL's ``MultiStep``, with the done flags moved to the window's end."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl._utils import DEFAULT_DONE_KEYS
from torchrl.data.postprocs import MultiStep


class NStepReturns:
    """Rewrites a collector's batch ``[..., T]`` into n-step transitions before it is stored.

    Each step ``t`` becomes ``(s_t, a_t, Σ_{k<m} γᵏ r_{t+k}, s_{t+m})`` with ``m = n_steps``, or
    fewer where the episode (or the batch) ends first, and ``steps_to_next_obs = m``, from which
    TorchRL's TD(0) estimators discount the bootstrap by ``γᵐ``. TorchRL's ``MultiStep`` shifts
    every ``"next"`` entry except the done flags; a window that reaches a termination must not
    bootstrap, so here ``("next", "done" / "terminated" / "truncated")`` are taken from the
    window's last step as well.

    The returns are uncorrected (as in Rainbow): the ε-greedy actions inside a window count as
    the policy's. The one-step rewards stay under ``("next", "original_reward")``.

    Args:
        gamma: the discount (the loss's).
        n_steps: window length, ``>= 1`` (1: the batch is returned as it is).

    Examples:
        >>> from tensordict import TensorDict
        >>> done = torch.tensor([[False, False, True, False]])[..., None]
        >>> batch = TensorDict({"observation": torch.arange(4.)[None, :, None],
        ...     "next": {"observation": torch.arange(1., 5.)[None, :, None], "reward": done.float(),
        ...              "done": done, "terminated": done}}, batch_size=[1, 4])
        >>> out = NStepReturns(gamma=0.5, n_steps=2)(batch)
        >>> out["next", "reward"].flatten().tolist(), out["steps_to_next_obs"].flatten().tolist()
        ([0.0, 0.5, 1.0, 0.0], [2, 2, 1, 1])
        >>> out["next", "terminated"].flatten().tolist()
        [False, True, True, False]
    """

    def __init__(self, *, gamma: float, n_steps: int) -> None:
        if isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 1:
            raise ValueError(f"n_steps must be a positive int, got {n_steps!r}")
        if n_steps > 1 and not 0 < gamma <= 1:
            raise ValueError(f"n-step returns need gamma in (0, 1], got {gamma!r}")
        self.n_steps = n_steps
        self._multi_step = MultiStep(gamma=gamma, n_steps=n_steps) if n_steps > 1 else None

    def __call__(self, batch: TensorDictBase) -> TensorDictBase:
        """The n-step version of ``batch`` (time along its last dim); ``batch`` itself is unchanged."""
        if self._multi_step is None:
            return batch
        out = self._multi_step(batch)
        time_dim = batch.ndim - 1
        steps = out.get("steps_to_next_obs")  # [..., T]
        last = (torch.arange(batch.shape[-1], device=steps.device) + steps - 1).to(torch.long)
        for key in DEFAULT_DONE_KEYS:
            flag = batch.get(("next", key), None)
            if flag is not None:
                index = last.reshape(*last.shape, *([1] * (flag.ndim - last.ndim))).expand_as(flag)
                out.set(("next", key), flag.gather(time_dim, index))
        return out
