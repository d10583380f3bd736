"""Argument and action validation shared by the environments.

Every check raises :class:`ValueError` or :class:`TypeError` with a message that names the bad
value and what was expected (never ``assert``).
"""

from __future__ import annotations

import numbers
from collections.abc import Collection
from typing import Any

import numpy as np

MIN_IMAGE_SIZE = 16
MAX_IMAGE_SIZE = 512


def check_int(name: str, value: Any, low: int, high: int | None = None) -> int:
    """Return ``value`` as an ``int`` if it is an integer in ``[low, high]``.

    Args:
        name: argument name used in the error message.
        value: the value to check (``bool`` is rejected).
        low: smallest allowed value.
        high: largest allowed value, or ``None`` for no upper bound.

    Examples:
        >>> check_int("size", 7, 5, 15)
        7
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an int, got {value!r} of type {type(value).__name__}")
    value = int(value)
    if value < low or (high is not None and value > high):
        bound = f"[{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{name} must be in {bound}, got {value}")
    return value


def check_float(name: str, value: Any, low: float, high: float) -> float:
    """Return ``value`` as a ``float`` if it is a real number in ``[low, high]``.

    Examples:
        >>> check_float("gamma", 0.9, 0.0, 1.0)
        0.9
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not low <= value <= high:
        raise ValueError(f"{name} must be in [{low}, {high}], got {value}")
    return value


def check_choice(name: str, value: Any, choices: Collection[Any]) -> Any:
    """Return ``value`` if it is one of ``choices``.

    Examples:
        >>> check_choice("sort_by", "shape", ("shape", "color"))
        'shape'
    """
    if value not in choices:
        raise ValueError(f"{name} must be one of {sorted(choices)!r}, got {value!r}")
    return value


def check_image_size(value: Any, name: str = "image_size") -> int:
    """Check a square image side length (pixels)."""
    return check_int(name, value, MIN_IMAGE_SIZE, MAX_IMAGE_SIZE)


def check_gamma(gamma: Any) -> float:
    """Check a discount factor in ``[0, 1]``."""
    return check_float("gamma", gamma, 0.0, 1.0)


def check_action(action: Any, n_actions: int) -> int:
    """Return a discrete action as an ``int`` in ``[0, n_actions)``.

    Accepts Python ints, NumPy integer scalars and 0-d / single-element integer arrays (what
    Gymnasium and TorchRL pass). Floats, bools and strings are rejected with :class:`TypeError`.

    Examples:
        >>> check_action(np.int64(2), 4)
        2
    """
    if isinstance(action, np.ndarray):
        if action.size != 1 or not np.issubdtype(action.dtype, np.integer):
            raise TypeError(
                f"action must be an integer scalar, got an array of shape {action.shape} "
                f"and dtype {action.dtype}"
            )
        action = action.reshape(()).item()
    if isinstance(action, (bool, np.bool_)) or not isinstance(action, numbers.Integral):
        raise TypeError(
            f"action must be an int in [0, {n_actions}), got {action!r} "
            f"of type {type(action).__name__}"
        )
    action = int(action)
    if not 0 <= action < n_actions:
        raise ValueError(f"action must be in [0, {n_actions}), got {action}")
    return action
