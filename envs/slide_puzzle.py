"""Sliding-tile puzzle from pixels (``torchrl_elm/SlidePuzzle-v0``)."""

from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple

import cv2
import numpy as np

from envs.base import PixelEnv
from envs.oracle import ShortestPathOracle
from envs.validation import check_float, check_int

MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1))
"""Row/column deltas of the blank for actions 0 up, 1 down, 2 left, 3 right."""

EXACT_MAX_TILES = 9
"""Shapes with at most this many cells get the full state space solved by BFS (3x3: 181,440)."""

MAX_DEPTH_EXACT = 200
MAX_DEPTH_LIMITED = 16
"""Largest ``scramble_depth`` for exact shapes / larger shapes (radius-limited BFS)."""


class PuzzleState(NamedTuple):
    """Full state: ``tiles[i]`` is the tile at cell ``i`` (row-major), 0 is the blank."""

    tiles: tuple[int, ...]


def _neighbours(perms: np.ndarray, rows: int, cols: int, action: int) -> tuple[np.ndarray, ...]:
    """Apply ``action`` to every row of ``perms``; return ``(moved perms, valid mask)``."""
    blank = np.argmax(perms == 0, axis=1)
    r, c = np.divmod(blank, cols)
    nr, nc = r + MOVES[action][0], c + MOVES[action][1]
    valid = (nr >= 0) & (nr < rows) & (nc >= 0) & (nc < cols)
    perms, blank, target = perms[valid], blank[valid], (nr * cols + nc)[valid]
    moved = perms.copy()
    idx = np.arange(len(perms))
    moved[idx, blank] = perms[idx, target]
    moved[idx, target] = 0
    return moved, valid


def _rank(perms: np.ndarray) -> np.ndarray:
    """Lehmer rank of each row of ``perms`` (a perfect hash onto ``[0, n!)``)."""
    n = perms.shape[1]
    rank = np.zeros(len(perms), dtype=np.int64)
    for i in range(n - 1):
        smaller = (perms[:, i + 1 :] < perms[:, i : i + 1]).sum(axis=1)
        rank += smaller * math.factorial(n - 1 - i)
    return rank


def _code(perms: np.ndarray) -> np.ndarray:
    """Pack each row (<= 16 cells, values < 16) into a uint64, 4 bits per cell."""
    shifts = (4 * np.arange(perms.shape[1])).astype(np.uint64)
    return (perms.astype(np.uint64) << shifts).sum(axis=1, dtype=np.uint64)


def goal_state(rows: int, cols: int) -> tuple[int, ...]:
    """The solved board: tiles 1..n-1 in row-major order, blank last."""
    return tuple(range(1, rows * cols)) + (0,)


@functools.lru_cache(maxsize=8)
def exact_distances(rows: int, cols: int) -> np.ndarray:
    """Distance to the goal of every permutation (indexed by Lehmer rank); -1 = unsolvable.

    Full breadth-first search from the goal, vectorized level by level; computed once per
    shape and cached (3x3: 181,440 solvable states, well under a second).
    """
    n = rows * cols
    dist = np.full(math.factorial(n), -1, dtype=np.int16)
    frontier = np.array([goal_state(rows, cols)], dtype=np.int8)
    dist[_rank(frontier)] = 0
    depth = 0
    while len(frontier):
        depth += 1
        candidates = np.concatenate([_neighbours(frontier, rows, cols, a)[0] for a in range(4)])
        ranks = _rank(candidates)
        ranks, first = np.unique(ranks, return_index=True)
        new = dist[ranks] < 0
        dist[ranks[new]] = depth
        frontier = candidates[first[new]]
    dist.setflags(write=False)
    return dist


@functools.lru_cache(maxsize=8)
def limited_distances(rows: int, cols: int, radius: int) -> tuple[np.ndarray, np.ndarray]:
    """BFS from the goal up to ``radius`` moves, for shapes too large to enumerate.

    Returns:
        ``(codes, distances)``: sorted uint64 board codes (see :func:`_code`) of every state
        within ``radius`` of the goal, and their exact distances. States not listed are more
        than ``radius`` moves away.
    """
    previous = np.zeros(0, dtype=np.uint64)
    frontier = np.array([goal_state(rows, cols)], dtype=np.int8)
    current = _code(frontier)
    all_codes, all_dist = [current], [np.zeros(1, np.int16)]
    for depth in range(1, radius + 1):
        candidates = np.concatenate([_neighbours(frontier, rows, cols, a)[0] for a in range(4)])
        codes, first = np.unique(_code(candidates), return_index=True)
        # the move graph is bipartite: a neighbour of depth d-1 is at depth d-2 or d
        new = ~np.isin(codes, previous, assume_unique=True)
        previous, current, frontier = current, codes[new], candidates[first[new]]
        all_codes.append(current)
        all_dist.append(np.full(len(current), depth, np.int16))
    codes = np.concatenate(all_codes)
    order = np.argsort(codes)
    return codes[order], np.concatenate(all_dist)[order]


@functools.lru_cache(maxsize=16)
def tile_sprites(rows: int, cols: int, image_size: int) -> np.ndarray:
    """Cached tile images ``(rows * cols, th, tw, 3)``: index 0 is the blank, k shows "k".

    Drawn with ``cv2.putText`` at 4x resolution and reduced with area interpolation so the
    numbers stay readable at 64x64.
    """
    th, tw = image_size // rows, image_size // cols
    up = 4
    sprites = np.empty((rows * cols, th, tw, 3), dtype=np.uint8)
    for k in range(rows * cols):
        big = np.full((th * up, tw * up, 3), (40, 40, 48), np.uint8)
        if k:
            border = max(up, th * up // 16)
            cv2.rectangle(
                big, (border, border), (tw * up - border, th * up - border), (250, 225, 160), -1
            )
            text = str(k)
            scale = min(th, tw) * up / 28.0 / (1.0 if k < 10 else 1.3)
            thick = max(2, int(scale * 2.2))
            (w, h), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, thick)
            org = ((tw * up - w) // 2, (th * up + h) // 2)
            cv2.putText(big, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, (20, 20, 20), thick)
        sprites[k] = cv2.resize(big, (tw, th), interpolation=cv2.INTER_AREA)
    sprites.setflags(write=False)
    return sprites


class SlidePuzzleEnv(ShortestPathOracle, PixelEnv):
    """Solve a scrambled sliding-tile puzzle, observing the board with numbered tiles.

    * **State**: the board (which tile is in which cell). Image: cream tiles with their
      numbers, the blank is dark.
    * **Actions** (``Discrete(4)``): move the *blank* 0 up, 1 down, 2 left, 3 right (i.e. slide
      the neighbouring tile into the hole). A move off the board leaves the board unchanged.
    * **Start**: the solved board scrambled by a random walk of ``scramble_depth`` blank moves
      that never immediately undoes the previous move; if the walk happens to end solved
      (possible on 2x2) one more move is made. The true distance is at most the walk length.
    * **Reward**: +1 on the step that solves the puzzle, 0 otherwise.
    * **Termination**: when solved. **Truncation**: ``max_episode_steps`` = 100 (registration).
    * **Success** (``info["is_success"]``): True on the solving step.
    * **Oracle**: BFS distances from the goal, ``Q*(s, a) = gamma ** d(s')``. Exact over the
      whole state space for boards of at most 9 cells (computed once per shape and cached at
      module level: 3x3 takes ~0.3 s). For larger boards (e.g. 4x4) the BFS is limited to
      ``scramble_depth + 1`` moves from the goal: Q* is exact for every state within
      ``scramble_depth`` moves (all the oracle ever visits from a scramble); further states
      report :meth:`goal_distance` ``None`` and their Q* uses the lower bound
      ``scramble_depth + 2`` (an upper bound on Q*).

    Difficulty knobs: ``rows``/``cols`` (2-4 each) and ``scramble_depth`` (the curriculum knob:
    1..200 for boards of at most 9 cells, 1..16 for larger ones). ``min_scramble_depth`` makes
    the walk's length a uniform draw from ``[min_scramble_depth, scramble_depth]`` each episode:
    a start distribution to train on that also holds the near-solved boards the deep ones pass
    through (evaluate without it: ``eval_env_kwargs`` in a run's config).
    ``full_depth_probability`` makes that many of the curriculum's walks exactly
    ``scramble_depth`` long (the rest stay uniform on the range): the boards the env is scored on
    come up that much more often in training, while the short walks still find the goal early.

    Args:
        rows: board rows, in ``[2, 4]``.
        cols: board columns, in ``[2, 4]``.
        scramble_depth: length of the scrambling random walk (its longest, with ``min_scramble_depth``).
        min_scramble_depth: shortest walk, in ``[1, scramble_depth]``; ``None``: every walk is
            ``scramble_depth`` long.
        full_depth_probability: with a range of walk lengths, the probability in ``[0, 1]`` that
            an episode's walk is ``scramble_depth`` long; otherwise its length is uniform on the
            range. 0: uniform. Without a range every walk is full length anyway.
        image_size: observation side in pixels.
        render_mode: ``None`` or ``"rgb_array"``.
        render_size: side of rendered frames (defaults to ``image_size``).

    Examples:
        >>> import envs, gymnasium
        >>> env = gymnasium.make("torchrl_elm/SlidePuzzle-v0", scramble_depth=4)
        >>> obs, info = env.reset(seed=0)
        >>> env.unwrapped.goal_distance() <= 4
        True
        >>> curriculum = gymnasium.make("torchrl_elm/SlidePuzzle-v0", min_scramble_depth=1, full_depth_probability=0.5)
        >>> curriculum.unwrapped.full_depth_probability  # half the walks 10 moves, half 1 to 10
        0.5
    """

    state_type = PuzzleState

    def __init__(
        self,
        *,
        rows: int = 3,
        cols: int = 3,
        scramble_depth: int = 10,
        min_scramble_depth: int | None = None,
        full_depth_probability: float = 0.0,
        image_size: int = 64,
        render_mode: str | None = None,
        render_size: int | None = None,
    ) -> None:
        super().__init__(
            n_actions=4, image_size=image_size, render_mode=render_mode, render_size=render_size
        )
        self.rows = check_int("rows", rows, 2, 4)
        self.cols = check_int("cols", cols, 2, 4)
        self.exact = self.rows * self.cols <= EXACT_MAX_TILES
        max_depth = MAX_DEPTH_EXACT if self.exact else MAX_DEPTH_LIMITED
        self.scramble_depth = check_int("scramble_depth", scramble_depth, 1, max_depth)
        self.min_scramble_depth = (self.scramble_depth if min_scramble_depth is None else
                                   check_int("min_scramble_depth", min_scramble_depth, 1, self.scramble_depth))
        self.full_depth_probability = check_float("full_depth_probability", full_depth_probability, 0.0, 1.0)
        self._sprites = tile_sprites(self.rows, self.cols, self.image_size)
        th, tw = self._sprites.shape[1:3]
        self._top = (self.image_size - th * self.rows) // 2
        self._left = (self.image_size - tw * self.cols) // 2
        self._canvas = np.full((self.image_size, self.image_size, 3), (40, 40, 48), np.uint8)
        self._goal = goal_state(self.rows, self.cols)
        self._tiles: np.ndarray | None = None

    # -- dynamics -------------------------------------------------------------------------
    def _move(self, tiles: tuple[int, ...], blank: int, action: int) -> tuple[int, ...] | None:
        r, c = divmod(blank, self.cols)
        nr, nc = r + MOVES[action][0], c + MOVES[action][1]
        if not (0 <= nr < self.rows and 0 <= nc < self.cols):
            return None
        moved = list(tiles)
        target = nr * self.cols + nc
        moved[blank], moved[target] = moved[target], 0
        return tuple(moved)

    def _draw_state(self, rng: np.random.Generator) -> PuzzleState:
        tiles, last = self._goal, None
        steps = 0
        if self.min_scramble_depth == self.scramble_depth:
            depth = self.scramble_depth
        elif self.full_depth_probability and rng.random() < self.full_depth_probability:
            depth = self.scramble_depth
        else:
            depth = int(rng.integers(self.min_scramble_depth, self.scramble_depth + 1))
        while steps < depth or tiles == self._goal:
            blank = tiles.index(0)
            options = [
                a
                for a in range(4)
                if (last is None or a != last ^ 1) and self._move(tiles, blank, a) is not None
            ]
            action = options[int(rng.integers(len(options)))]
            tiles, last = self._move(tiles, blank, action), action
            steps += 1
        return PuzzleState(tiles)

    def _new_episode(self) -> None:
        self._set(self._draw_state(self.np_random))

    def _set(self, state: PuzzleState) -> None:
        self._tiles = np.array(state.tiles, dtype=np.int64)

    def _successor(self, tiles: tuple[int, ...], action: int) -> tuple[int, ...]:
        moved = self._move(tiles, tiles.index(0), action)
        return tiles if moved is None else moved

    def _transition(self, action: int) -> tuple[float, bool, bool, dict[str, Any]]:
        tiles = self._successor(tuple(self._tiles.tolist()), action)
        self._tiles = np.array(tiles, dtype=np.int64)
        solved = tiles == self._goal
        return float(solved), solved, solved, {}

    # -- rendering ------------------------------------------------------------------------
    def _observe(self) -> np.ndarray:
        th, tw = self._sprites.shape[1:3]
        board = self._sprites[self._tiles].reshape(self.rows, self.cols, th, tw, 3)
        board = board.transpose(0, 2, 1, 3, 4).reshape(self.rows * th, self.cols * tw, 3)
        if board.shape[:2] == (self.image_size, self.image_size):
            return np.ascontiguousarray(board)
        image = self._canvas.copy()
        image[self._top : self._top + board.shape[0], self._left : self._left + board.shape[1]] = (
            board
        )
        return image

    # -- oracle ---------------------------------------------------------------------------
    def get_state(self) -> PuzzleState:
        """Return the current board as a :class:`PuzzleState` (the board lives in an array)."""
        self._require_reset()
        return PuzzleState(tuple(self._tiles.tolist()))

    def _check_state(self, state: PuzzleState) -> None:
        if sorted(state.tiles) != list(range(self.rows * self.cols)):
            raise ValueError(
                f"state.tiles must be a permutation of 0..{self.rows * self.cols - 1}, "
                f"got {state.tiles}"
            )

    def _distances(self, boards: list[tuple[int, ...]]) -> np.ndarray:
        """Goal distances of ``boards``; -1 where unknown (beyond the limited BFS radius)."""
        perms = np.array(boards, dtype=np.int64)
        if self.exact:
            return exact_distances(self.rows, self.cols)[_rank(perms)].astype(np.int64)
        codes, dist = limited_distances(self.rows, self.cols, self.scramble_depth + 1)
        query = _code(perms)
        pos = np.minimum(np.searchsorted(codes, query), len(codes) - 1)
        found = codes[pos] == query
        return np.where(found, dist[pos], -1).astype(np.int64)

    def goal_distance(self) -> int | None:
        """Moves to solve the current board; ``None`` if beyond the known radius (4x4)."""
        self._require_reset()
        d = int(self._distances([tuple(self._tiles.tolist())])[0])
        return None if d < 0 else d

    def _successor_distances(self) -> np.ndarray:
        tiles = tuple(self._tiles.tolist())
        d = self._distances([self._successor(tiles, a) for a in range(4)])
        return np.where(d < 0, self.scramble_depth + 2, d)
