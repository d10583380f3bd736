"""Rock-paper-scissors against a gesturing opponent, from pixels
(``torchrl_elm/RockPaperScissors-v0``)."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from envs.base import PixelEnv
from envs.gestures import GESTURES, SKIN_TONES, gesture_mask
from envs.image_folder import load_image_folder
from envs.oracle import episode_tail_value
from envs.rendering import Look, draw_progress, premultiplied_sprite, render_sprite, sample_look
from envs.validation import check_choice, check_float, check_gamma, check_int

ROCK, PAPER, SCISSORS = 0, 1, 2
"""Gesture / action indices."""

OPPONENTS = ("uniform", "biased", "patterned")
REVEALS = ("current", "previous")


def payoff(action: int, move: int) -> float:
    """+1 if ``action`` beats ``move`` (paper > rock > scissors > paper), 0 tie, -1 loss."""
    if action == move:
        return 0.0
    return 1.0 if action == (move + 1) % 3 else -1.0


_PAYOFF = np.array([[payoff(a, m) for m in range(3)] for a in range(3)])
"""``_PAYOFF[action, move]``."""


@functools.lru_cache(maxsize=32)
def hand_sprite(gesture: int, skin: int) -> np.ndarray:
    """Cached premultiplied RGBA sprite of ``gesture`` in skin tone ``skin``."""
    return premultiplied_sprite(gesture_mask(GESTURES[gesture]), SKIN_TONES[skin])


class HandImage(NamedTuple):
    """How a gesture is drawn: procedural :class:`Look` and skin tone, or a photo index."""

    look: Look | None
    skin: int
    photo: int


class RPSState(NamedTuple):
    """Full state.

    Attributes:
        round: rounds played so far in this episode.
        wins: rounds won so far in this episode.
        phase: index into ``pattern`` of the opponent's move this round (patterned only, else 0).
        shown: the gesture in the image (this round's move if ``reveal="current"``, the previous
            round's move if ``reveal="previous"``).
        hand: how the shown gesture is drawn.
    """

    round: int
    wins: int
    phase: int
    shown: int
    hand: HandImage


class RockPaperScissorsEnv(PixelEnv):
    """Play rock-paper-scissors against an opponent whose hand gesture is in the image.

    What the image shows (``reveal``) is the design choice that makes each opponent learnable:

    * ``reveal="current"`` (default for ``"uniform"`` and ``"biased"``): the image is the
      opponent's gesture *this round*; the optimal policy reads it and plays the counter
      (a pure gesture-recognition task, +1 every round).
    * ``reveal="previous"`` (default for ``"patterned"``): the image is the opponent's gesture of
      the *previous* round and the agent must predict the next one. A ``"patterned"`` opponent
      plays the deterministic cycle ``pattern`` (default rock -> paper -> scissors), so the
      previous gesture determines the next and the optimal policy still wins every round; with
      repeats in the pattern (e.g. ``(0, 0, 1, 2)``) one frame is ambiguous and frames must be
      stacked (``CatFrames``): Q* is then that of the full state (the cycle phase). Against
      ``"uniform"`` the previous gesture carries no information (Q* = 0 for every action);
      against ``"biased"`` the best action counters the most likely gesture.

    * **State**: round index, opponent phase, the shown gesture and its rendering (rotation,
      scale, shift, mirror, skin tone, lighting, noise). Image: the hand on a lit background and a
      progress bar of rounds played along the bottom edge.
    * **Actions** (``Discrete(3)``): 0 rock, 1 paper, 2 scissors.
    * **Reward**: +1 win, 0 tie, -1 loss.
    * **Termination**: after ``rounds`` rounds. **Truncation**: never in practice (registration
      ``max_episode_steps`` = 100 = the largest ``rounds``).
    * **Success** (``info["is_success"]``): on the last round, True iff every round was won.
    * **Oracle**: with ``p`` the opponent's distribution this round given the state and ``v``
      the best expected reward per future round, ``Q*(s, a) = sum_m p(m) r(a, m)
      + gamma * v * (1 - gamma ** (k - 1)) / (1 - gamma)`` with ``k`` rounds left.

    Difficulty knobs: ``opponent``, ``reveal``, ``probs``, ``pattern``, ``rounds``; or real photos
    via ``image_dir`` (subfolders ``rock/``, ``paper/``, ``scissors/``).

    Args:
        opponent: ``"uniform"``, ``"biased"`` or ``"patterned"``.
        reveal: ``"current"`` or ``"previous"``; ``None`` picks the default described above.
        probs: the biased opponent's probabilities of rock, paper, scissors.
        pattern: the patterned opponent's cycle of gestures (indices 0-2).
        rounds: rounds per episode, in ``[1, 100]``.
        image_dir: optional dataset folder with ``rock/``, ``paper/``, ``scissors/`` subfolders.
        image_size: observation side in pixels.
        render_mode: ``None`` or ``"rgb_array"``.
        render_size: side of rendered frames (defaults to ``image_size``).

    Examples:
        >>> import envs, gymnasium
        >>> env = gymnasium.make("torchrl_elm/RockPaperScissors-v0")
        >>> obs, info = env.reset(seed=0)
        >>> shown = env.unwrapped.get_state().shown
        >>> env.unwrapped.optimal_actions() == [(shown + 1) % 3]
        True
    """

    state_type = RPSState
    state_article = "an"

    def __init__(
        self,
        *,
        opponent: str = "uniform",
        reveal: str | None = None,
        probs: Sequence[float] = (0.5, 0.3, 0.2),
        pattern: Sequence[int] = (ROCK, PAPER, SCISSORS),
        rounds: int = 10,
        image_dir: str | None = None,
        image_size: int = 64,
        render_mode: str | None = None,
        render_size: int | None = None,
    ) -> None:
        super().__init__(
            n_actions=3, image_size=image_size, render_mode=render_mode, render_size=render_size
        )
        self.opponent = check_choice("opponent", opponent, OPPONENTS)
        if reveal is None:
            reveal = "previous" if opponent == "patterned" else "current"
        self.reveal = check_choice("reveal", reveal, REVEALS)
        probs = np.array([check_float("probs[i]", p, 0.0, 1.0) for p in probs], dtype=np.float64)
        if probs.shape != (3,) or not np.isclose(probs.sum(), 1.0):
            raise ValueError(f"probs must be 3 probabilities summing to 1, got {probs.tolist()}")
        pattern = tuple(check_int("pattern[i]", m, 0, 2) for m in pattern)
        if not pattern:
            raise ValueError("pattern must hold at least one gesture index in {0, 1, 2}")
        self.probs = probs if opponent == "biased" else np.full(3, 1.0 / 3.0)
        self.pattern = pattern
        self._cumulative = np.cumsum(self.probs)[:2]
        self.rounds = check_int("rounds", rounds, 1, 100)
        self.image_dir = image_dir
        self._photos = None
        if image_dir is not None:
            self._photos = load_image_folder(image_dir, self.image_size, GESTURES)[1]
        self._state: RPSState | None = None
        self._hand_image: np.ndarray | None = None

    # -- opponent -------------------------------------------------------------------------
    def move_distribution(self) -> np.ndarray:
        """Distribution of the opponent's move this round given the state (what Q* uses)."""
        self._require_reset()
        return self._distribution(self._state)

    def _distribution(self, state: RPSState) -> np.ndarray:
        if self.reveal == "current":
            return np.eye(3)[state.shown]
        if self.opponent == "patterned":
            return np.eye(3)[self.pattern[state.phase]]
        return self.probs

    def _future_value(self) -> float:
        """Best expected reward of a future round."""
        if self.reveal == "current" or self.opponent == "patterned":
            return 1.0
        return float((_PAYOFF @ self.probs).max())

    def _opponent_move(self, rng: np.random.Generator, phase: int) -> int:
        if self.opponent == "patterned":
            return self.pattern[phase]
        return int(np.searchsorted(self._cumulative, rng.random(), side="right"))

    def _draw_hand(self, rng: np.random.Generator, move: int) -> HandImage:
        if self._photos is not None:
            return HandImage(None, 0, int(rng.integers(len(self._photos[move]))))
        look = sample_look(rng, max_angle=45.0, scale=(0.7, 0.95))
        return HandImage(look, int(rng.integers(len(SKIN_TONES))), 0)

    def _draw_state(self, rng: np.random.Generator, round_: int) -> RPSState:
        phase = int(rng.integers(len(self.pattern))) if self.opponent == "patterned" else 0
        if self.reveal == "current":
            shown = self._opponent_move(rng, phase)
        else:  # the previous round's move
            previous = (phase - 1) % len(self.pattern)
            shown = self._opponent_move(rng, previous)
        return RPSState(round_, round_, phase, shown, self._draw_hand(rng, shown))

    # -- dynamics -------------------------------------------------------------------------
    def _new_episode(self) -> None:
        self._set(self._draw_state(self.np_random, 0))

    def _set(self, state: RPSState) -> None:
        self._state = state
        hand = state.hand
        if self._photos is not None:
            self._hand_image = self._photos[state.shown][hand.photo]
        else:
            sprite = hand_sprite(state.shown, hand.skin)
            self._hand_image = render_sprite(sprite, self.image_size, hand.look)

    def _transition(self, action: int) -> tuple[float, bool, bool, dict[str, Any]]:
        state, rng = self._state, self.np_random
        if self.reveal == "current":
            move = state.shown
        else:
            move = self._opponent_move(rng, state.phase)
        reward = payoff(action, move)
        wins = state.wins + int(reward > 0)
        played = state.round + 1
        terminated = played == self.rounds
        phase = (state.phase + 1) % len(self.pattern) if self.opponent == "patterned" else 0
        if terminated:
            next_state = state._replace(round=played, wins=wins)
        else:
            shown = self._opponent_move(rng, phase) if self.reveal == "current" else move
            next_state = RPSState(played, wins, phase, shown, self._draw_hand(rng, shown))
        self._set(next_state)
        success = terminated and wins == self.rounds
        return reward, terminated, success, {"opponent_move": np.array(move, dtype=np.int64)}

    def _observe(self) -> np.ndarray:
        image = self._hand_image.copy()
        draw_progress(image, self._state.round, self.rounds)
        return image

    # -- oracle ---------------------------------------------------------------------------
    def _expected_rewards(self) -> np.ndarray:
        return _PAYOFF @ self._distribution(self._state)

    def optimal_actions(self) -> list[int]:
        self._require_reset()
        r = self._expected_rewards()
        return np.flatnonzero(r >= r.max() - 1e-12).tolist()

    def q_star(self, gamma: float) -> np.ndarray:
        self._require_reset()
        gamma = check_gamma(gamma)
        left = self.rounds - self._state.round
        tail = episode_tail_value(self._future_value(), left - 1, gamma)
        return self._expected_rewards() + gamma * tail

    def evaluation_states(self, n: int, seed: int) -> list[RPSState]:
        rng = self._eval_rng(seed)
        n = check_int("n", n, 1)
        return [self._draw_state(rng, int(rng.integers(self.rounds))) for _ in range(n)]
