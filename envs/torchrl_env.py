"""Build the environments as TorchRL ``GymEnv``s with ``is_success`` in the tensordict."""

from __future__ import annotations

from typing import Any


def make_torchrl_env(env_id: str, *, info_keys: tuple[str, ...] = ("is_success",), **kwargs: Any):
    """A :class:`torchrl.envs.GymEnv` of ``env_id`` whose tensordicts carry ``info_keys``.

    TorchRL drops Gymnasium's ``info`` dict unless an info-dict reader is set; this helper sets
    :class:`torchrl.envs.libs.gym.default_info_dict_reader` with a boolean spec for
    ``is_success`` (every env reports it at reset and at every step), so it appears as
    ``td["is_success"]`` after reset and ``td["next", "is_success"]`` after a step. The function
    is importable (picklable), so it also serves as ``create_env_fn`` of ``ParallelEnv``
    through ``functools.partial``.

    Args:
        env_id: a registered id, e.g. ``"torchrl_elm/Maze-v0"``.
        info_keys: boolean info keys to expose.
        **kwargs: forwarded to ``GymEnv`` (and from there to ``gymnasium.make``).

    Examples:
        >>> from envs.torchrl_env import make_torchrl_env
        >>> env = make_torchrl_env("torchrl_elm/Maze-v0", size=5)
        >>> _ = env.set_seed(0)
        >>> td = env.rollout(3, break_when_any_done=False)
        >>> td["next", "is_success"].shape
        torch.Size([3])
    """
    import torch
    from torchrl.data import Unbounded
    from torchrl.envs import GymEnv
    from torchrl.envs.libs.gym import default_info_dict_reader

    import envs  # noqa: F401  (registers the ids, also inside worker processes)

    env = GymEnv(env_id, **kwargs)
    spec = {key: Unbounded((), dtype=torch.bool) for key in info_keys}
    env.set_info_dict_reader(default_info_dict_reader(list(info_keys), spec=spec))
    return env
