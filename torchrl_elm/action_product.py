"""One discrete action set over a continuous ``Box`` of any dimension: the product of its bins.

TorchRL's ``ActionDiscretizer`` bins each action dimension on its own (a ``MultiCategorical`` /
``MultiOneHot`` action: one choice per dimension). Q-learning with one least-squares head needs
*one* action set: :class:`ProductActionDiscretizer` exposes the ``prod(bins)`` combinations of
per-dimension bins as one ``OneHot`` action and maps the chosen combination back to its
per-dimension bins (C order: the last dimension varies fastest) before ``ActionDiscretizer``
turns them into the continuous action. The product grows as ``bins ** dims``, so
:func:`joint_action_count` caps it.

Examples:
    >>> from torchrl.envs import GymEnv, TransformedEnv
    >>> env = TransformedEnv(GymEnv("Pendulum-v1"), ProductActionDiscretizer(num_intervals=5))
    >>> env.action_spec
    OneHot(
        shape=torch.Size([5]),
        space=CategoricalBox(n=5),
        device=cpu,
        dtype=torch.int64,
        domain=discrete)
    >>> env.rollout(3)["action"].shape
    torch.Size([3, 5])
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase
from torchrl.data import OneHot
from torchrl.envs import ActionDiscretizer

from torchrl_elm.config import ConfigError

MAX_JOINT_ACTIONS = 4096
"""The most joint actions a discretized Box may have (the head solves one system per action)."""


def joint_action_count(bins: int, shape: tuple[int, ...], *, cap: int = MAX_JOINT_ACTIONS) -> int:
    """``bins ** dims`` for an action of ``shape``, or a ConfigError naming it when above ``cap``.

    Examples:
        >>> joint_action_count(5, (2,))
        25
    """
    if len(shape) != 1:
        raise ConfigError(f"discretize supports flat (1-d) Box actions; this env's action has shape {shape}")
    count = bins ** shape[0]
    if count > cap:
        raise ConfigError(f"discretize={bins} over {shape[0]} action dimensions gives {bins}**{shape[0]} = "
                          f"{count} joint actions, more than the cap of {cap}: use fewer bins")
    return count


class ProductActionDiscretizer(ActionDiscretizer):
    """``ActionDiscretizer`` whose action is one one-hot over every combination of per-dimension bins.

    Args:
        num_intervals: bins per action dimension.
        action_key: the env's continuous action key.
    """

    def __init__(self, num_intervals: int, action_key: str = "action") -> None:
        super().__init__(num_intervals=num_intervals, action_key=action_key, categorical=True)

    def transform_input_spec(self, input_spec):
        input_spec = super().transform_input_spec(input_spec)  # MultiCategorical(nvec) per dimension
        key = self.out_keys_inv[0]
        per_dim = input_spec["full_action_spec", key]
        count = math.prod(int(n) for n in self.nvec.reshape(-1).tolist())
        batch = per_dim.shape[:-1]
        input_spec["full_action_spec", key] = OneHot(count, shape=(*batch, count), device=per_dim.device,
                                                     dtype=torch.int64)
        return input_spec

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        key = self.out_keys_inv[0]
        if getattr(self, "intervals", None) is None:
            self._init()
        joint = tensordict.get(key).argmax(-1)  # the first maximum, as OneHot.to_numpy does
        bins = torch.stack(torch.unravel_index(joint, tuple(self.nvec.reshape(-1).tolist())), -1)
        tensordict.set(key, bins)
        return super()._inv_call(tensordict)
