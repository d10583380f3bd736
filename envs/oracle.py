"""The oracle protocol every environment implements: exact Q* and optimal actions.

The environments are small enough that the optimal action-value function is known exactly, either
by breadth-first search over the state graph (arm, maze, puzzle) or in closed form (sorting,
rock-paper-scissors). :class:`OracleMixin` fixes the public API; an evaluation set built with
:meth:`OracleMixin.sample_eval_set` feeds Q-RMSE and optimal-action-accuracy figures.
:class:`ShortestPathOracle` implements it for the shortest-path tasks from successor distances.

The methods live on the base environment, so reach them through the wrapper stack with
``env.unwrapped``::

    env = gymnasium.make("torchrl_elm/Maze-v0")
    env.reset(seed=0)
    env.unwrapped.q_star(0.95)
"""

from __future__ import annotations

from abc import abstractmethod
from typing import Any

import numpy as np

from envs.validation import check_gamma, check_int


def bfs_q_values(successor_distances: np.ndarray, gamma: float) -> np.ndarray:
    """Q* of a shortest-path task with reward 1 on the step that reaches the goal, 0 otherwise.

    With ``d(s')`` the number of steps from the successor ``s'`` to the goal (0 if ``s'`` is the
    goal, where the episode terminates), ``Q*(s, a) = gamma ** d(s')``: the reward 1 arrives after
    ``d(s') + 1`` steps and is discounted ``d(s')`` times.

    Args:
        successor_distances: integer array, ``d(T(s, a))`` for every action ``a``.
        gamma: discount factor in ``[0, 1]``.

    Examples:
        >>> bfs_q_values(np.array([0, 1, 2]), 0.5)
        array([1.  , 0.5 , 0.25])
    """
    gamma = check_gamma(gamma)
    return np.power(gamma, successor_distances.astype(np.float64))


def episode_tail_value(per_step_value: float, remaining: int, gamma: float) -> float:
    """Discounted value ``sum_{j=0}^{remaining-1} gamma**j * per_step_value``.

    Examples:
        >>> episode_tail_value(1.0, 3, 0.5)
        1.75
    """
    if gamma == 1.0:
        return per_step_value * remaining
    return per_step_value * (1.0 - gamma**remaining) / (1.0 - gamma)


class OracleMixin:
    """Exact-oracle API shared by the five environments.

    Subclasses implement :meth:`get_state`, :meth:`set_state`, :meth:`optimal_actions`,
    :meth:`q_star` and :meth:`evaluation_states`; :meth:`sample_eval_set` is built on them.
    States are opaque, picklable, immutable values (tuples or frozen dataclasses).
    """

    @abstractmethod
    def get_state(self) -> Any:
        """Return the full current state (enough to reproduce the observation)."""

    @abstractmethod
    def set_state(self, state: Any) -> np.ndarray:
        """Put the environment in ``state`` and return its observation.

        The time-limit counter of a ``TimeLimit`` wrapper is not touched: call ``reset`` first
        when you want to continue an episode from ``state``.
        """

    @abstractmethod
    def optimal_actions(self) -> list[int]:
        """Actions that are optimal in the current state (for every ``gamma`` in ``(0, 1)``)."""

    @abstractmethod
    def q_star(self, gamma: float) -> np.ndarray:
        """Exact ``Q*(s, a)`` for the current state, shape ``(n_actions,)``, float64."""

    @abstractmethod
    def evaluation_states(self, n: int, seed: int) -> list[Any]:
        """``n`` states drawn from the reset distribution with their own RNG ``seed``."""

    def sample_eval_set(self, n: int, seed: int, gamma: float) -> dict[str, np.ndarray]:
        """Observations, exact Q* and optimal-action masks of ``n`` evaluation states.

        The environment's current state is restored afterwards (if it had one).

        Args:
            n: number of states.
            seed: seed of the state sampler (independent of the environment's own RNG).
            gamma: discount factor of the Q* targets.

        Returns:
            ``dict(observations=(n, H, W, 3) uint8, q_star=(n, A) float64,
            optimal_action_mask=(n, A) bool, states=the n states of evaluation_states(n, seed))``.

        Examples:
            >>> import envs, gymnasium
            >>> env = gymnasium.make("torchrl_elm/Maze-v0")
            >>> _ = env.reset(seed=0)
            >>> data = env.unwrapped.sample_eval_set(8, seed=1, gamma=0.95)
            >>> data["observations"].shape, data["q_star"].shape
            ((8, 64, 64, 3), (8, 4))
        """
        n = check_int("n", n, 1)
        gamma = check_gamma(gamma)
        try:
            saved = self.get_state()
        except RuntimeError:  # not reset yet
            saved = None
        states = self.evaluation_states(n, seed)
        observations, q_values, masks = [], [], []
        for state in states:
            observations.append(self.set_state(state))
            q = self.q_star(gamma)
            mask = np.zeros(q.shape, dtype=bool)
            mask[self.optimal_actions()] = True
            q_values.append(q)
            masks.append(mask)
        if saved is not None:
            self.set_state(saved)
        return {
            "observations": np.stack(observations),
            "q_star": np.stack(q_values),
            "optimal_action_mask": np.stack(masks),
            "states": states,
        }


class ShortestPathOracle(OracleMixin):
    """Oracle of a shortest-path task (reward 1 on reaching the goal), from goal distances.

    Mix in before :class:`~envs.base.PixelEnv` (``class MazeEnv(ShortestPathOracle, PixelEnv)``,
    which provides ``_require_reset`` and ``_eval_rng``). Subclasses implement
    :meth:`_successor_distances` and :meth:`_draw_state`; :meth:`optimal_actions`,
    :meth:`q_star` (via :func:`bfs_q_values`) and :meth:`evaluation_states` are built on them.
    """

    @abstractmethod
    def _successor_distances(self) -> np.ndarray:
        """Integer array of goal distances ``d(T(s, a))`` of every action's successor."""

    @abstractmethod
    def _draw_state(self, rng: np.random.Generator) -> Any:
        """A state drawn from the reset distribution with ``rng``."""

    def optimal_actions(self) -> list[int]:
        """Actions that are optimal in the current state (for every ``gamma`` in ``(0, 1)``).

        Returns:
            The actions whose successor is closest to the goal, ascending.

        Raises:
            RuntimeError: before the first ``reset``.
        """
        self._require_reset()
        d = self._successor_distances()
        return np.flatnonzero(d == d.min()).tolist()

    def q_star(self, gamma: float) -> np.ndarray:
        """Exact ``Q*(s, a)`` for the current state, shape ``(n_actions,)``, float64.

        Args:
            gamma: discount factor in ``[0, 1]``.

        Returns:
            ``gamma ** d(s')`` for every action (see :func:`bfs_q_values`).

        Raises:
            RuntimeError: before the first ``reset``.
            ValueError: ``gamma`` is outside ``[0, 1]``.
        """
        self._require_reset()
        return bfs_q_values(self._successor_distances(), gamma)

    def evaluation_states(self, n: int, seed: int) -> list[Any]:
        """``n`` states drawn from the reset distribution with their own RNG ``seed``.

        Args:
            n: number of states, at least 1.
            seed: seed of the sampler (independent of the environment's own RNG).

        Returns:
            ``n`` states accepted by ``set_state``.
        """
        rng = self._eval_rng(seed)
        return [self._draw_state(rng) for _ in range(check_int("n", n, 1))]
