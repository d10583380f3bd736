"""Base class of the pixel environments: spaces, seeding, action checks, rendering."""

from __future__ import annotations

from abc import abstractmethod
from typing import Any, ClassVar

import cv2
import gymnasium as gym
import numpy as np
from gymnasium import spaces

from envs.oracle import OracleMixin
from envs.validation import check_action, check_choice, check_image_size


class PixelEnv(gym.Env, OracleMixin):
    """A discrete-action Gymnasium env observing ``(H, W, 3)`` uint8 RGB images.

    Subclasses implement :meth:`_new_episode` (draw the initial state from ``self.np_random``),
    :meth:`_transition` (apply a validated action), :meth:`_set` (install a state) and
    :meth:`_observe` (render the current state into a fresh array), plus the remaining
    :class:`~envs.oracle.OracleMixin` methods. :meth:`get_state` returns ``self._state`` and
    :meth:`set_state` accepts instances of the class attribute :attr:`state_type` (validated
    further by the optional :meth:`_check_state` hook).

    Args:
        n_actions: size of the discrete action space.
        image_size: side of the square observation, in ``[16, 512]``.
        render_mode: ``None`` or ``"rgb_array"``.
        render_size: side of the image returned by :meth:`render` (nearest-neighbour upscale of
            the observation); defaults to ``image_size``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 8}

    state_type: ClassVar[type] = tuple
    """Class of the states :meth:`get_state` returns and :meth:`set_state` accepts."""

    state_article: ClassVar[str] = "a"
    """Indefinite article before ``state_type``'s name in error messages ("a" or "an")."""

    def __init__(
        self,
        *,
        n_actions: int,
        image_size: int,
        render_mode: str | None,
        render_size: int | None,
    ) -> None:
        self.image_size = check_image_size(image_size)
        if render_mode is not None:
            check_choice("render_mode", render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self.render_size = (
            self.image_size if render_size is None else check_image_size(render_size, "render_size")
        )
        self.observation_space = spaces.Box(
            0, 255, (self.image_size, self.image_size, 3), dtype=np.uint8
        )
        self.action_space = spaces.Discrete(n_actions)
        self._n_actions = n_actions
        self._obs: np.ndarray | None = None

    # -- subclass hooks -------------------------------------------------------------------
    @abstractmethod
    def _new_episode(self) -> None:
        """Draw the initial state of an episode from ``self.np_random``."""

    @abstractmethod
    def _transition(self, action: int) -> tuple[float, bool, bool, dict[str, Any]]:
        """Apply ``action``; return ``(reward, terminated, is_success, extra_info)``."""

    @abstractmethod
    def _set(self, state: Any) -> None:
        """Make ``state`` (an instance of :attr:`state_type`) the current state."""

    @abstractmethod
    def _observe(self) -> np.ndarray:
        """Render the current state into a new ``(H, W, 3)`` uint8 array."""

    def _check_state(self, state: Any) -> None:
        """Validate a :attr:`state_type` instance beyond its type; raise ``ValueError`` if bad.

        The default accepts every instance.
        """

    # -- Gymnasium API --------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._new_episode()
        self._obs = self._observe()
        return self._obs, {"is_success": np.array(False)}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = check_action(action, self._n_actions)
        if self._obs is None:
            raise RuntimeError(f"{type(self).__name__}.step() called before reset()")
        reward, terminated, success, extra = self._transition(action)
        self._obs = self._observe()
        info = {"is_success": np.array(bool(success)), **extra}
        return self._obs, float(reward), bool(terminated), False, info

    def render(self) -> np.ndarray | None:
        """The current observation, upscaled to ``render_size`` (``rgb_array`` mode)."""
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode='rgb_array'")
            return None
        if self._obs is None:
            raise RuntimeError(f"{type(self).__name__}.render() called before reset()")
        if self.render_size == self.image_size:
            return self._obs.copy()
        size = (self.render_size, self.render_size)
        return cv2.resize(self._obs, size, interpolation=cv2.INTER_NEAREST)

    # -- oracle state ---------------------------------------------------------------------
    def get_state(self) -> Any:
        """Return the full current state (enough to reproduce the observation).

        Returns:
            The current :attr:`state_type` instance (immutable).

        Raises:
            RuntimeError: before the first ``reset``.
        """
        self._require_reset()
        return self._state

    def set_state(self, state: Any) -> np.ndarray:
        """Put the environment in ``state`` and return its observation.

        The time-limit counter of a ``TimeLimit`` wrapper is not touched: call ``reset`` first
        when you want to continue an episode from ``state``.

        Args:
            state: a :attr:`state_type` instance, e.g. from :meth:`get_state` or
                :meth:`evaluation_states`.

        Returns:
            A copy of the new observation, ``(H, W, 3)`` uint8.

        Raises:
            TypeError: ``state`` is not a :attr:`state_type`.
            ValueError: :meth:`_check_state` rejects ``state``.
        """
        if not isinstance(state, self.state_type):
            raise TypeError(
                f"state must be {self.state_article} {self.state_type.__name__}, "
                f"got {type(state).__name__}"
            )
        self._check_state(state)
        self._set(state)
        self._obs = self._observe()
        return self._obs.copy()

    # -- helpers --------------------------------------------------------------------------
    def _require_reset(self) -> None:
        if self._obs is None:
            raise RuntimeError(f"{type(self).__name__}: call reset() first")

    def _eval_rng(self, seed: int) -> np.random.Generator:
        return np.random.default_rng(seed)
