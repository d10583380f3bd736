"""The Gymnasium env of a run before TorchRL wraps it: ``gymnasium.make``, the user's wrappers, presets.

``env_wrappers`` entries name a ``gymnasium.Wrapper`` subclass (or any callable taking the env
and returning an env) by import path, ``module.path:Name`` or ``module.path.Name``, with optional
keyword arguments; they are applied in order, innermost first, to the env ``gymnasium.make``
built. With ``from_pixels`` an env whose own observation TorchRL cannot convert (a ``Text`` or
``Graph`` space, say) is observed through its ``render()`` frames alone.

Examples:
    >>> from torchrl_elm.config import load_config
    >>> cfg = load_config(env="CartPole-v1", env_wrappers=[
    ...     {"wrapper": "gymnasium.wrappers:TimeLimit", "kwargs": {"max_episode_steps": 50}}])
    >>> env, _ = make_gym_env(cfg)
    >>> type(env).__name__, env.spec.max_episode_steps
    ('TimeLimit', 50)
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

import gymnasium
from gymnasium import spaces

from torchrl_elm.atari import atari_wrappers, check_atari_id, is_ale_id
from torchrl_elm.config import ConfigError, TrainConfig

_CONVERTIBLE = (spaces.Box, spaces.Discrete, spaces.MultiDiscrete, spaces.MultiBinary)
"""Leaf spaces TorchRL's Gym wrapper turns into specs (inside any ``Dict`` / ``Tuple``)."""


def import_wrapper(path: str) -> Callable[..., gymnasium.Env]:
    """The wrapper class or factory named ``module.path:Name`` or ``module.path.Name``.

    Raises:
        ConfigError: naming ``path`` when it cannot be imported, or when it names a class that is
            not a ``gymnasium.Wrapper`` or something that is not callable.

    Examples:
        >>> import_wrapper("gymnasium.wrappers.TimeLimit").__name__
        'TimeLimit'
    """
    module_name, sep, name = path.partition(":") if ":" in path else path.rpartition(".")
    if not sep or not module_name or not name:
        raise ConfigError(f"env_wrappers entry {path!r} must be an import path 'module.path:ClassName'")
    try:
        target: Any = importlib.import_module(module_name)
        for part in name.split("."):
            target = getattr(target, part)
    except (ImportError, AttributeError) as err:
        raise ConfigError(f"env_wrappers entry {path!r} cannot be imported: {err}") from err
    if isinstance(target, type) and not issubclass(target, gymnasium.Wrapper):
        raise ConfigError(f"env_wrappers entry {path!r} is the class {target.__name__}, "
                          "expected a gymnasium.Wrapper subclass")
    if not callable(target):
        raise ConfigError(f"env_wrappers entry {path!r} is a {type(target).__name__}, "
                          "expected a gymnasium.Wrapper subclass or a callable env -> env")
    return target


def _wrap(env: gymnasium.Env, entry: str | dict[str, Any]) -> gymnasium.Env:
    path, kwargs = (entry, {}) if isinstance(entry, str) else (entry["wrapper"], entry.get("kwargs", {}))
    wrapper = import_wrapper(path)
    try:
        wrapped = wrapper(env, **kwargs)
    except TypeError as err:
        raise ConfigError(f"bad kwargs {kwargs!r} for env wrapper {path!r}: {err}") from err
    if not isinstance(wrapped, gymnasium.Env):
        raise ConfigError(f"env wrapper {path!r} returned a {type(wrapped).__name__}, expected a gymnasium.Env")
    return wrapped


def unconvertible_space(space: spaces.Space, key: str = "observation") -> tuple[str, spaces.Space] | None:
    """The first ``(key, leaf space)`` inside ``space`` that TorchRL cannot convert, or None.

    Examples:
        >>> unconvertible_space(spaces.Dict(text=spaces.Text(5), x=spaces.Discrete(2)))
        ('observation/text', Text(1, 5, charset=...))
    """
    if isinstance(space, spaces.Dict):
        children = space.spaces.items()
    elif isinstance(space, spaces.Tuple):
        children = ((str(i), s) for i, s in enumerate(space.spaces))
    else:
        return None if isinstance(space, _CONVERTIBLE) else (key, space)
    for name, child in children:
        found = unconvertible_space(child, f"{key}/{name}")
        if found is not None:
            return found
    return None


def make_gym_env(cfg: TrainConfig, *, evaluation: bool = False) -> tuple[gymnasium.Env, bool]:
    """``gymnasium.make(cfg.env)`` with the preset's and the user's wrappers, in that order.

    Args:
        cfg: the run's configuration.
        evaluation: build the env evaluations score: ``eval_env_kwargs`` applied, and the Atari
            preset keeps the game's rewards (training clips them to their sign), as TorchRL's DQN
            Atari example does.

    Returns:
        The env, and whether its observation already *is* the rendered frame: ``from_pixels`` on
        an env whose own observation TorchRL cannot convert, observed through
        ``gymnasium.wrappers.AddRenderObservation(render_only=True)``.

    Raises:
        ConfigError: for a bad wrapper entry, an ``ALE/`` id without ``ale_py``, or (without
            ``from_pixels``) an observation space TorchRL cannot convert.
    """
    check_atari_id(cfg)
    kwargs = cfg.env_kwargs_for(evaluation=evaluation)
    if cfg.from_pixels:
        kwargs.setdefault("render_mode", "rgb_array")
    if cfg.preset == "atari" and is_ale_id(cfg.env):
        kwargs.setdefault("frameskip", 1)  # the preset skips frames itself (max-pooled)
    env = gymnasium.make(cfg.env, **kwargs)
    if cfg.preset == "atari":
        env = atari_wrappers(env, clip_rewards=not evaluation)
    for entry in cfg.env_wrappers:
        env = _wrap(env, entry)
    bad = unconvertible_space(env.observation_space)
    if bad is None:
        return env, False
    if not cfg.from_pixels:
        env.close()
        raise ConfigError(f"{cfg.env!r} has an observation {bad[0]!r} of space {bad[1]} that TorchRL cannot "
                          "convert; pass --from-pixels to observe its render() frames instead")
    return gymnasium.wrappers.AddRenderObservation(env, render_only=True), True
