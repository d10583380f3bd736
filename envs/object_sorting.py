"""Sort objects into bins by shape or colour, from pixels (``torchrl_elm/ObjectSorting-v0``)."""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import cv2
import numpy as np

from envs.base import PixelEnv
from envs.image_folder import load_image_folder
from envs.oracle import episode_tail_value
from envs.rendering import (
    SPRITE_RES,
    Look,
    draw_progress,
    premultiplied_sprite,
    render_sprite,
    sample_look,
)
from envs.validation import check_choice, check_gamma, check_int

SHAPES = ("circle", "square", "triangle", "star", "hexagon", "cross")
COLORS = {
    "red": (220, 40, 40),
    "green": (40, 180, 60),
    "blue": (50, 80, 230),
    "yellow": (240, 210, 40),
    "magenta": (230, 60, 200),
    "cyan": (40, 200, 220),
}
"""Shape and colour classes (the first ``n_classes`` of the sorting attribute are used)."""


class SortObject(NamedTuple):
    """One object. Procedural: ``shape`` and ``color`` class plus its :class:`Look`.

    With ``image_dir``: ``shape`` is the class-folder index, ``color`` the image index within
    that folder and ``look`` is ``None``.
    """

    shape: int
    color: int
    look: Look | None


class SortingState(NamedTuple):
    """Full state: objects sorted so far, mistakes so far, and the object to sort now."""

    sorted_count: int
    mistakes: int
    item: SortObject


def _polygon(canvas: np.ndarray, radius: float, corners: int, inner: float | None = None) -> None:
    n = corners * (2 if inner else 1)
    angles = -np.pi / 2 + np.arange(n) * 2 * np.pi / n
    radii = np.where(np.arange(n) % 2 == 1, radius * inner, radius) if inner else radius
    points = np.stack([64 + radii * np.cos(angles), 64 + radii * np.sin(angles)], axis=1)
    cv2.fillPoly(canvas, [np.round(points).astype(np.int32)], 255, cv2.LINE_AA)


@functools.lru_cache(maxsize=8)
def shape_mask(name: str) -> np.ndarray:
    """Cached ``(128, 128)`` uint8 silhouette of shape ``name``, centred, read-only."""
    canvas = np.zeros((SPRITE_RES, SPRITE_RES), np.uint8)
    if name == "circle":
        cv2.circle(canvas, (64, 64), 52, 255, -1, cv2.LINE_AA)
    elif name == "square":
        cv2.rectangle(canvas, (20, 20), (108, 108), 255, -1, cv2.LINE_AA)
    elif name == "triangle":
        _polygon(canvas, 60, 3)
    elif name == "star":
        _polygon(canvas, 62, 5, inner=0.45)
    elif name == "hexagon":
        _polygon(canvas, 56, 6)
    elif name == "cross":
        cv2.rectangle(canvas, (48, 12), (80, 116), 255, -1)
        cv2.rectangle(canvas, (12, 48), (116, 80), 255, -1)
    else:
        raise ValueError(f"shape must be one of {SHAPES}, got {name!r}")
    canvas.setflags(write=False)
    return canvas


@functools.lru_cache(maxsize=64)
def object_sprite(shape: int, color: int) -> np.ndarray:
    """Cached premultiplied RGBA sprite of shape class ``shape`` in colour class ``color``."""
    return premultiplied_sprite(shape_mask(SHAPES[shape]), tuple(COLORS.values())[color])


class ObjectSortingEnv(PixelEnv):
    """Put each arriving object into the bin of its class, observing an image of the object.

    * **State**: the object on the conveyor (shape, colour, rotation, size, position, lighting,
      noise) and the episode's progress. Image: the object on a lit grey background, with a
      progress bar along the bottom edge showing how many objects are done (so the remaining
      horizon, and hence Q*, is visible).
    * **Actions** (``Discrete(n_classes)``): the bin. The right bin is the object's class under
      ``sort_by``: its shape (the colour then varies freely over all 6 colours) or its colour
      (the shape varies over all 6 shapes).
    * **Reward**: +1 for the right bin, -1 for a wrong one.
    * **Termination**: after ``objects_per_episode`` objects. **Truncation**: never in practice
      (registration ``max_episode_steps`` = 100 = the largest ``objects_per_episode``).
    * **Success** (``info["is_success"]``): on the last step, True iff every object of the
      episode went to the right bin (False on other steps). ``info["correct"]`` tells whether
      the current step's bin was right.
    * **Oracle**: the next object is random but every object can be sorted correctly, so with
      ``m`` objects left (including the current one)
      ``Q*(s, a) = r(s, a) + gamma * (1 - gamma ** (m - 1)) / (1 - gamma)``.

    Difficulty knobs: ``n_classes`` (bins, 2-6), ``sort_by``, ``objects_per_episode``; or a real
    photo dataset via ``image_dir`` (one subfolder per class, sorted by name; labels are the
    folder order; ``sort_by`` is ignored).

    Args:
        n_classes: number of bins. Defaults to 4 (procedural) or the number of class folders.
        sort_by: ``"shape"`` or ``"color"``.
        objects_per_episode: objects per episode, in ``[1, 100]``.
        image_dir: optional dataset folder ``image_dir/<class>/*.png``.
        image_size: observation side in pixels.
        render_mode: ``None`` or ``"rgb_array"``.
        render_size: side of rendered frames (defaults to ``image_size``).

    Examples:
        >>> import envs, gymnasium
        >>> env = gymnasium.make("torchrl_elm/ObjectSorting-v0", sort_by="color", n_classes=3)
        >>> obs, info = env.reset(seed=0)
        >>> item = env.unwrapped.get_state().item
        >>> env.unwrapped.optimal_actions() == [item.color]  # the bin of the object's colour
        True
    """

    state_type = SortingState

    def __init__(
        self,
        *,
        n_classes: int | None = None,
        sort_by: str = "shape",
        objects_per_episode: int = 10,
        image_dir: str | None = None,
        image_size: int = 64,
        render_mode: str | None = None,
        render_size: int | None = None,
    ) -> None:
        check_choice("sort_by", sort_by, ("shape", "color"))
        photos = None
        if image_dir is not None:
            class_names, photos = load_image_folder(image_dir, image_size)
            if n_classes is not None and n_classes != len(class_names):
                raise ValueError(
                    f"n_classes={n_classes!r} but image_dir {str(image_dir)!r} has "
                    f"{len(class_names)} class folders {list(class_names)}"
                )
            n_classes = len(class_names)
        elif n_classes is None:
            n_classes = 4
        n_classes = check_int("n_classes", n_classes, 2, 6 if photos is None else 1000)
        super().__init__(
            n_actions=n_classes,
            image_size=image_size,
            render_mode=render_mode,
            render_size=render_size,
        )
        self.n_classes = n_classes
        self.sort_by = sort_by
        self.objects_per_episode = check_int("objects_per_episode", objects_per_episode, 1, 100)
        self.image_dir = image_dir
        self._photos = photos
        self.class_names = (
            class_names
            if photos is not None
            else (SHAPES if sort_by == "shape" else tuple(COLORS))[:n_classes]
        )
        self._state: SortingState | None = None
        self._item_image: np.ndarray | None = None

    # -- dynamics -------------------------------------------------------------------------
    def label(self, item: SortObject) -> int:
        """The right bin of ``item``."""
        if self._photos is not None or self.sort_by == "shape":
            return item.shape
        return item.color

    def _draw_item(self, rng: np.random.Generator) -> SortObject:
        if self._photos is not None:
            cls = int(rng.integers(self.n_classes))
            return SortObject(cls, int(rng.integers(len(self._photos[cls]))), None)
        label = int(rng.integers(self.n_classes))
        other = int(rng.integers(len(SHAPES)))
        shape, color = (label, other) if self.sort_by == "shape" else (other, label)
        return SortObject(shape, color, sample_look(rng, scale=(0.45, 0.8)))

    def _new_episode(self) -> None:
        self._set(SortingState(0, 0, self._draw_item(self.np_random)))

    def _set(self, state: SortingState) -> None:
        self._state = state
        item = state.item
        if self._photos is not None:
            self._item_image = self._photos[item.shape][item.color]
        else:
            sprite = object_sprite(item.shape, item.color)
            self._item_image = render_sprite(sprite, self.image_size, item.look)

    def _transition(self, action: int) -> tuple[float, bool, bool, dict[str, Any]]:
        state = self._state
        correct = action == self.label(state.item)
        done = state.sorted_count + 1
        mistakes = state.mistakes + (not correct)
        terminated = done == self.objects_per_episode
        item = state.item if terminated else self._draw_item(self.np_random)
        self._set(SortingState(done, mistakes, item))
        success = terminated and mistakes == 0
        return (1.0 if correct else -1.0), terminated, success, {"correct": np.array(bool(correct))}

    def _observe(self) -> np.ndarray:
        image = self._item_image.copy()
        draw_progress(image, self._state.sorted_count, self.objects_per_episode)
        return image

    # -- oracle ---------------------------------------------------------------------------
    def optimal_actions(self) -> list[int]:
        self._require_reset()
        return [self.label(self._state.item)]

    def q_star(self, gamma: float) -> np.ndarray:
        self._require_reset()
        gamma = check_gamma(gamma)
        remaining = self.objects_per_episode - self._state.sorted_count
        q = np.full(self.n_classes, -1.0)
        q[self.label(self._state.item)] = 1.0
        return q + gamma * episode_tail_value(1.0, remaining - 1, gamma)

    def evaluation_states(self, n: int, seed: int) -> list[SortingState]:
        rng = self._eval_rng(seed)
        states = []
        for _ in range(check_int("n", n, 1)):
            done = int(rng.integers(self.objects_per_episode))
            states.append(SortingState(done, 0, self._draw_item(rng)))
        return states
