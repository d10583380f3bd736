"""2D maze navigation from pixels (``torchrl_elm/Maze-v0``)."""

from __future__ import annotations

import functools
from collections import deque
from typing import Any, NamedTuple

import numpy as np

from envs.base import PixelEnv
from envs.oracle import ShortestPathOracle
from envs.rendering import cell_edges
from envs.validation import check_int

MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1))
"""Row/column deltas of actions 0 up, 1 down, 2 left, 3 right."""

_WALL = np.array([30, 30, 40], np.uint8)
_FLOOR = np.array([235, 235, 225], np.uint8)
_GOAL = np.array([40, 190, 60], np.uint8)
_AGENT = np.array([220, 40, 40], np.uint8)


class MazeState(NamedTuple):
    """Full state: the layout's seed, the agent cell and the goal cell (row, column)."""

    layout_seed: int
    agent: tuple[int, int]
    goal: tuple[int, int]


@functools.lru_cache(maxsize=256)
def generate_maze(size: int, layout_seed: int) -> np.ndarray:
    """A perfect maze by randomized depth-first search (recursive backtracker).

    Args:
        size: number of cells per side.
        layout_seed: seed of the generator; the same seed always gives the same maze.

    Returns:
        Read-only ``(size, size, 4)`` bool array, ``open[r, c, a]`` is True when action ``a``
        (up, down, left, right) leads out of cell ``(r, c)`` without hitting a wall.

    Examples:
        >>> generate_maze(5, 0).shape
        (5, 5, 4)
    """
    rng = np.random.default_rng(layout_seed)
    is_open = np.zeros((size, size, 4), dtype=bool)
    visited = np.zeros((size, size), dtype=bool)
    start = (int(rng.integers(size)), int(rng.integers(size)))
    visited[start] = True
    stack = [start]
    while stack:
        r, c = stack[-1]
        options = [
            a
            for a, (dr, dc) in enumerate(MOVES)
            if 0 <= r + dr < size and 0 <= c + dc < size and not visited[r + dr, c + dc]
        ]
        if not options:
            stack.pop()
            continue
        a = options[int(rng.integers(len(options)))]
        nr, nc = r + MOVES[a][0], c + MOVES[a][1]
        is_open[r, c, a] = True
        is_open[nr, nc, a ^ 1] = True  # opposite direction: 0<->1, 2<->3
        visited[nr, nc] = True
        stack.append((nr, nc))
    is_open.setflags(write=False)
    return is_open


@functools.lru_cache(maxsize=256)
def goal_distances(size: int, layout_seed: int, goal: tuple[int, int]) -> np.ndarray:
    """Breadth-first-search distance (steps) from every cell to ``goal``, read-only."""
    is_open = generate_maze(size, layout_seed)
    dist = np.full((size, size), -1, dtype=np.int64)
    dist[goal] = 0
    queue = deque([goal])
    while queue:
        r, c = queue.popleft()
        for a, (dr, dc) in enumerate(MOVES):
            if is_open[r, c, a] and dist[r + dr, c + dc] < 0:
                dist[r + dr, c + dc] = dist[r, c] + 1
                queue.append((r + dr, c + dc))
    dist.setflags(write=False)
    return dist


@functools.lru_cache(maxsize=64)
def _layout_background(size: int, layout_seed: int, image_size: int) -> np.ndarray:
    is_open = generate_maze(size, layout_seed)
    units = 2 * size + 1
    free = np.zeros((units, units), dtype=bool)
    free[1::2, 1::2] = True
    free[1:-1:2, 2:-1:2] = is_open[:, :-1, 3]  # passages to the right
    free[2:-1:2, 1:-1:2] = is_open[:-1, :, 1]  # passages downwards
    edges = cell_edges(units, image_size)
    unit_of_pixel = np.searchsorted(edges, np.arange(image_size), side="right") - 1
    image = np.where(free[unit_of_pixel][:, unit_of_pixel, None], _FLOOR, _WALL)
    image = np.ascontiguousarray(image.astype(np.uint8))
    image.setflags(write=False)
    return image


class MazeEnv(ShortestPathOracle, PixelEnv):
    """Navigate a perfect maze to the goal cell, observing a top-down RGB image.

    * **State**: the maze layout (identified by its generator seed), the agent's cell and the
      goal cell. Image: dark walls, light floor, green goal, red agent.
    * **Actions** (``Discrete(4)``): 0 up, 1 down, 2 left, 3 right. Moving into a wall leaves
      the agent in place.
    * **Reward**: +1 on the step that reaches the goal, 0 otherwise.
    * **Termination**: on reaching the goal. **Truncation**: ``max_episode_steps`` of the
      registration (200; pass ``max_episode_steps=2 * size**2`` to ``gymnasium.make`` for
      ``size > 10``: the longest shortest path of a ``size``-cell maze is below ``size**2``).
    * **Success** (``info["is_success"]``): True on the step that reaches the goal.
    * **Oracle**: BFS distances ``d`` to the goal; ``Q*(s, a) = gamma ** d(s')``.

    Difficulty knobs: ``size`` (cells per side, 5-15), ``new_maze_each_episode`` (a fresh layout
    every reset instead of one fixed layout), ``random_goal`` (goal anywhere instead of the
    bottom-right corner).

    Args:
        size: cells per side, in ``[5, 15]``.
        maze_seed: seed of the fixed layout (default 0). Not allowed together with
            ``new_maze_each_episode=True``.
        new_maze_each_episode: draw a new layout from the env's RNG at every reset.
        random_goal: place the goal uniformly at random instead of the bottom-right cell.
        image_size: observation side in pixels.
        render_mode: ``None`` or ``"rgb_array"``.
        render_size: side of rendered frames (defaults to ``image_size``).

    Examples:
        >>> import envs, gymnasium
        >>> env = gymnasium.make("torchrl_elm/Maze-v0", size=5)
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, bool(info["is_success"])
        ((64, 64, 3), False)
        >>> best = env.unwrapped.optimal_actions()[0]
        >>> obs, reward, terminated, truncated, info = env.step(best)
    """

    state_type = MazeState

    def __init__(
        self,
        *,
        size: int = 7,
        maze_seed: int | None = None,
        new_maze_each_episode: bool = False,
        random_goal: bool = False,
        image_size: int = 64,
        render_mode: str | None = None,
        render_size: int | None = None,
    ) -> None:
        super().__init__(
            n_actions=4, image_size=image_size, render_mode=render_mode, render_size=render_size
        )
        self.size = check_int("size", size, 5, 15)
        if new_maze_each_episode and maze_seed is not None:
            raise ValueError(
                f"maze_seed={maze_seed!r} fixes the layout; it cannot be combined with "
                "new_maze_each_episode=True (layouts then come from the reset seed)"
            )
        self.maze_seed = 0 if maze_seed is None else check_int("maze_seed", maze_seed, 0)
        self.new_maze_each_episode = bool(new_maze_each_episode)
        self.random_goal = bool(random_goal)
        edges = cell_edges(2 * self.size + 1, self.image_size)
        self._cell_lo = edges[1:-1:2]
        self._cell_hi = edges[2::2]
        self._state: MazeState | None = None
        self._episode_bg: np.ndarray | None = None

    # -- dynamics -------------------------------------------------------------------------
    def _draw_state(self, rng: np.random.Generator) -> MazeState:
        n = self.size
        layout = int(rng.integers(2**31)) if self.new_maze_each_episode else self.maze_seed
        goal = (int(rng.integers(n)), int(rng.integers(n))) if self.random_goal else (n - 1, n - 1)
        index = int(rng.integers(n * n - 1))
        index += index >= goal[0] * n + goal[1]  # skip the goal cell
        return MazeState(layout, divmod(index, n), goal)

    def _new_episode(self) -> None:
        self._set(self._draw_state(self.np_random))

    def _set(self, state: MazeState) -> None:
        self._state = state
        background = _layout_background(self.size, state.layout_seed, self.image_size)
        self._episode_bg = background.copy()
        self._fill(self._episode_bg, state.goal, _GOAL)

    def _successor(self, cell: tuple[int, int], action: int) -> tuple[int, int]:
        is_open = generate_maze(self.size, self._state.layout_seed)
        if not is_open[cell[0], cell[1], action]:
            return cell
        return cell[0] + MOVES[action][0], cell[1] + MOVES[action][1]

    def _transition(self, action: int) -> tuple[float, bool, bool, dict[str, Any]]:
        state = self._state
        agent = self._successor(state.agent, action)
        self._state = state._replace(agent=agent)
        reached = agent == state.goal
        return float(reached), reached, reached, {}

    # -- rendering ------------------------------------------------------------------------
    def _fill(self, image: np.ndarray, cell: tuple[int, int], color: np.ndarray) -> None:
        r, c = cell
        image[self._cell_lo[r] : self._cell_hi[r], self._cell_lo[c] : self._cell_hi[c]] = color

    def _observe(self) -> np.ndarray:
        image = self._episode_bg.copy()
        self._fill(image, self._state.agent, _AGENT)
        return image

    # -- oracle ---------------------------------------------------------------------------
    def goal_distance(self) -> int:
        """Shortest-path length (steps) from the agent to the goal."""
        self._require_reset()
        state = self._state
        return int(goal_distances(self.size, state.layout_seed, state.goal)[state.agent])

    def _successor_distances(self) -> np.ndarray:
        state = self._state
        dist = goal_distances(self.size, state.layout_seed, state.goal)
        return np.array([dist[self._successor(state.agent, a)] for a in range(4)])
