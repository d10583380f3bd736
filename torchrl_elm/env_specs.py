"""What Gymnasium's registration says of an env id, with this project's envs registered on demand.

Examples:
    >>> env_reward_threshold("CartPole-v1")
    475.0
    >>> at_env_defaults("torchrl_elm/SlidePuzzle-v0", {"scramble_depth": 10, "min_scramble_depth": None})
    True
    >>> at_env_defaults("torchrl_elm/SlidePuzzle-v0", {"scramble_depth": 6})
    False
"""

from __future__ import annotations

import inspect
from typing import Any

import gymnasium
from gymnasium.envs.registration import EnvSpec, load_env_creator


def import_project_envs(env_id: str) -> None:
    """Registers this project's ids (``torchrl_elm/...``, or ``envs:...``) before ``env_id`` is made."""
    if env_id.startswith("torchrl_elm/") or env_id.startswith("envs:"):
        import envs  # noqa: F401  (registers the project's ids)


def env_spec(env_id: str) -> EnvSpec:
    """``gymnasium.spec`` of ``env_id`` (``envs:Id`` read as ``Id``).

    Raises:
        gymnasium.error.Error: for an id that is not registered.
    """
    import_project_envs(env_id)
    return gymnasium.spec(env_id.split(":", 1)[-1] if env_id.startswith("envs:") else env_id)


def env_reward_threshold(env_id: str) -> float | None:
    """The ``reward_threshold`` of a registered Gymnasium id, or None."""
    try:
        return env_spec(env_id).reward_threshold
    except gymnasium.error.Error:
        return None


def scored_env_kwargs(env_kwargs: dict[str, Any], eval_env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The ``gymnasium.make`` keyword arguments of the envs a run is scored on: ``env_kwargs`` with
    ``eval_env_kwargs``' entries replacing theirs."""
    return {**env_kwargs, **eval_env_kwargs}


def at_env_defaults(env_id: str, kwargs: dict[str, Any]) -> bool:
    """Whether ``gymnasium.make(env_id, **kwargs)`` gives the env at its own defaults (its
    registration's kwargs, then its constructor's defaults)."""
    if not kwargs:
        return True
    spec = env_spec(env_id)
    creator = load_env_creator(spec.entry_point) if isinstance(spec.entry_point, str) else spec.entry_point
    defaults = {name: p.default for name, p in inspect.signature(creator).parameters.items()
                if p.default is not inspect.Parameter.empty}
    defaults.update(spec.kwargs)
    return all(name in defaults and defaults[name] == value for name, value in kwargs.items())
