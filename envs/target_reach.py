"""Planar arm reaching a target, from pixels (``torchrl_elm/TargetReach-v0``)."""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import cv2
import numpy as np

from envs.base import PixelEnv
from envs.oracle import ShortestPathOracle
from envs.validation import check_choice, check_float, check_int

LINK_LENGTHS = {2: (0.55, 0.45), 3: (0.40, 0.33, 0.27)}
"""Link lengths as fractions of the total reach."""

REACH = 0.45
"""Total reach of the arm as a fraction of the image side (the base sits at the centre)."""

_BACKGROUND = (245, 245, 240)
_TARGET = (40, 180, 60)
_ARM = (40, 70, 200)
_JOINT = (20, 20, 20)
_HAND = (220, 40, 40)


class ReachState(NamedTuple):
    """Full state: joint indices of the arm and of the (reachable) target configuration."""

    joints: tuple[int, ...]
    target: tuple[int, ...]


@functools.lru_cache(maxsize=16)
def joint_positions(links: int, joint_steps: int) -> np.ndarray:
    """Positions of base, joints and end effector for every grid configuration.

    Returns:
        Read-only ``(joint_steps ** links, links + 1, 2)`` float64 array in units of the total
        reach, configurations in C order of the joint indices (``np.ravel_multi_index``).
    """
    grids = np.meshgrid(*[np.arange(joint_steps)] * links, indexing="ij")
    relative = np.stack([g.ravel() for g in grids], axis=1) * (2 * np.pi / joint_steps)
    absolute = np.cumsum(relative, axis=1)
    lengths = np.asarray(LINK_LENGTHS[links])
    segments = np.stack([np.cos(absolute), np.sin(absolute)], axis=2) * lengths[None, :, None]
    points = np.concatenate([np.zeros((len(relative), 1, 2)), np.cumsum(segments, axis=1)], 1)
    points.setflags(write=False)
    return points


def torus_l1(configs: np.ndarray, goals: np.ndarray, joint_steps: int) -> np.ndarray:
    """Minimum over ``goals`` of the wrap-around L1 distance, for each row of ``configs``.

    Each action moves one joint by one grid step (joints wrap around), so this is exactly the
    breadth-first-search distance on the joint grid from a configuration to the goal set.
    """
    diff = np.abs(configs[:, None, :] - goals[None, :, :])
    return np.minimum(diff, joint_steps - diff).sum(axis=2).min(axis=1)


class TargetReachEnv(ShortestPathOracle, PixelEnv):
    """Bring the end effector of a planar arm onto a target, observing an RGB image.

    * **State**: joint angles on a grid of ``joint_steps`` values per joint (joints turn freely
      and wrap around; no self-collision) and the target, the end-effector position of another
      random grid configuration (so it is always reachable) — any configuration, or one of a
      fixed set of ``num_targets``. Image: blue arm from the image
      centre with a red end effector, green target disc whose radius is the success radius.
    * **Actions** (``Discrete(2 * links + 1)``): 0 no-op, ``2i + 1`` joint ``i`` +1 step,
      ``2i + 2`` joint ``i`` -1 step.
    * **Reward**: +1 on the step where the end effector comes within ``success_radius`` of the
      target, 0 otherwise.
    * **Termination**: on success. **Truncation**: ``max_episode_steps`` = 100 (registration);
      the worst case optimal path is ``links * joint_steps / 2`` steps (54 at the hardest
      setting).
    * **Success** (``info["is_success"]``): True on the terminating step.
    * **Oracle**: the BFS distance from a configuration to the set of configurations within the
      radius is the wrap-around L1 distance to its nearest member; ``Q*(s, a) = gamma ** d(s')``.

    Difficulty knobs: ``links`` (2 or 3), ``joint_steps`` (grid resolution), ``success_radius``,
    ``num_targets`` (how many target positions there are to learn).

    Args:
        links: number of links, 2 or 3.
        joint_steps: grid steps per joint revolution, in ``[8, 72]`` (default 24: 15 degrees).
        success_radius: success distance as a fraction of the total reach, in ``[0.02, 0.5]``.
        num_targets: ``None`` (default): each episode's target is a uniformly random grid
            configuration. An int ``k``: it is one of ``k`` configurations, drawn once (without
            replacement) by ``numpy.random.default_rng(target_set_seed)``, the same set for
            every episode, env seed and instance.
        target_set_seed: seed of that set.
        image_size: observation side in pixels.
        render_mode: ``None`` or ``"rgb_array"``.
        render_size: side of rendered frames (defaults to ``image_size``).

    Examples:
        >>> import envs, gymnasium
        >>> env = gymnasium.make("torchrl_elm/TargetReach-v0", links=3)
        >>> obs, info = env.reset(seed=0)
        >>> int(env.action_space.n)
        7
        >>> env.unwrapped.q_star(0.9).shape
        (7,)
        >>> env = gymnasium.make("torchrl_elm/TargetReach-v0", num_targets=4)
        >>> env.unwrapped.target_set.shape
        (4, 2)
    """

    state_type = ReachState

    def __init__(
        self,
        *,
        links: int = 2,
        joint_steps: int = 24,
        success_radius: float = 0.1,
        num_targets: int | None = None,
        target_set_seed: int = 0,
        image_size: int = 64,
        render_mode: str | None = None,
        render_size: int | None = None,
    ) -> None:
        check_choice("links", links, (2, 3))
        super().__init__(
            n_actions=2 * links + 1,
            image_size=image_size,
            render_mode=render_mode,
            render_size=render_size,
        )
        self.links = int(links)
        self.joint_steps = check_int("joint_steps", joint_steps, 8, 72)
        self.success_radius = check_float("success_radius", success_radius, 0.02, 0.5)
        self.target_set = self._target_set(num_targets, target_set_seed)
        self._points = joint_positions(self.links, self.joint_steps)
        scale = REACH * self.image_size
        center = (self.image_size - 1) / 2.0
        self._pixels = np.round(self._points * scale + center).astype(np.int32)
        self._thickness = max(1, self.image_size // 24)
        self._background = np.full((self.image_size, self.image_size, 3), _BACKGROUND, np.uint8)
        cv2.circle(
            self._background, (int(center), int(center)), int(round(scale)), (225, 225, 220), 1
        )
        self._state: ReachState | None = None
        self._goal_configs: np.ndarray | None = None

    def _target_set(self, num_targets: int | None, seed: int) -> np.ndarray | None:
        """The ``(num_targets, links)`` joint indices of the fixed targets, or ``None``."""
        if num_targets is None:
            return None
        configs = self.joint_steps**self.links
        k = check_int("num_targets", num_targets, 1, configs)
        chosen = np.random.default_rng(check_int("target_set_seed", seed, 0)).choice(configs, k, replace=False)
        targets = np.stack(np.unravel_index(np.sort(chosen), (self.joint_steps,) * self.links), axis=1)
        targets.setflags(write=False)
        return targets

    # -- dynamics -------------------------------------------------------------------------
    def _index(self, joints: tuple[int, ...]) -> int:
        return int(np.ravel_multi_index(joints, (self.joint_steps,) * self.links))

    def _within(self, joints: tuple[int, ...], target: tuple[int, ...]) -> bool:
        ee = self._points[self._index(joints), -1]
        goal = self._points[self._index(target), -1]
        return bool(np.hypot(*(ee - goal)) <= self.success_radius)

    def _draw_state(self, rng: np.random.Generator) -> ReachState:
        shape = (self.links,)
        if self.target_set is None:
            target = tuple(int(v) for v in rng.integers(self.joint_steps, size=shape))
        else:
            target = tuple(int(v) for v in self.target_set[rng.integers(len(self.target_set))])
        while True:
            joints = tuple(int(v) for v in rng.integers(self.joint_steps, size=shape))
            if not self._within(joints, target):
                return ReachState(joints, target)

    def _new_episode(self) -> None:
        self._set(self._draw_state(self.np_random))

    def _set(self, state: ReachState) -> None:
        self._state = state
        self._goal_configs = None  # computed lazily by the oracle
        self._episode_bg = self._background.copy()
        tx, ty = self._pixels[self._index(state.target), -1]
        radius = max(2, int(round(self.success_radius * REACH * self.image_size)))
        cv2.circle(self._episode_bg, (int(tx), int(ty)), radius, _TARGET, -1, cv2.LINE_AA)

    def _successor(self, joints: tuple[int, ...], action: int) -> tuple[int, ...]:
        if action == 0:
            return joints
        joint, sign = (action - 1) // 2, 1 if action % 2 == 1 else -1
        moved = list(joints)
        moved[joint] = (moved[joint] + sign) % self.joint_steps
        return tuple(moved)

    def _transition(self, action: int) -> tuple[float, bool, bool, dict[str, Any]]:
        state = self._state
        joints = self._successor(state.joints, action)
        self._state = state._replace(joints=joints)
        reached = self._within(joints, state.target)
        return float(reached), reached, reached, {}

    # -- rendering ------------------------------------------------------------------------
    def _observe(self) -> np.ndarray:
        image = self._episode_bg.copy()
        points = self._pixels[self._index(self._state.joints)]
        cv2.polylines(image, [points], False, _ARM, self._thickness, cv2.LINE_AA)
        for x, y in points[:-1]:
            cv2.circle(image, (int(x), int(y)), self._thickness, _JOINT, -1)
        x, y = points[-1]
        cv2.circle(image, (int(x), int(y)), self._thickness + 1, _HAND, -1)
        return image

    # -- oracle ---------------------------------------------------------------------------
    def goal_configurations(self) -> np.ndarray:
        """Joint indices ``(k, links)`` of every configuration within the success radius."""
        self._require_reset()
        if self._goal_configs is None:
            goal = self._points[self._index(self._state.target), -1]
            ee = self._points[:, -1]
            inside = np.flatnonzero(np.hypot(*(ee - goal).T) <= self.success_radius)
            shape = (self.joint_steps,) * self.links
            self._goal_configs = np.stack(np.unravel_index(inside, shape), axis=1)
        return self._goal_configs

    def goal_distance(self) -> int:
        """Minimum number of steps from the current configuration to the success region."""
        goals = self.goal_configurations()
        return int(torus_l1(np.array([self._state.joints]), goals, self.joint_steps)[0])

    def _successor_distances(self) -> np.ndarray:
        joints = self._state.joints
        configs = np.array([self._successor(joints, a) for a in range(self._n_actions)])
        return torus_l1(configs, self.goal_configurations(), self.joint_steps)
