"""The ``preset: atari`` preprocessing, as TorchRL's DQN Atari example does it, on Gymnasium wrappers.

TorchRL's ``sota-implementations/dqn/utils_atari.py`` runs the ALE env with a frame skip of 4,
random no-ops at reset, reward sign, an end-of-life signal for the loss, grayscale, an 84 × 84
resize and 4 stacked frames. Here the env-side steps are Gymnasium wrappers (seeded by the env's
own ``reset(seed=...)``, so evaluations replay exactly and batched envs get them per sub-env):

* :class:`NoopReset`: up to 30 no-op (action 0) steps after each reset;
* ``MaxAndSkipObservation(skip=4)``: each action repeated 4 frames, rewards summed, the last two
  frames max-pooled (ALE sprites flicker);
* ``TransformReward(np.sign)``: rewards clipped to their sign, in training only (evaluations
  score the game's own rewards);
* :class:`EndOfLife`: ``info["end_of_life"]`` is true when the episode terminates or a life
  (``info["lives"]``, which ALE envs report) is lost; the loss bootstraps on it instead of
  ``terminated``, while episodes still end at game over.

The image steps are the run's own transforms with the preset's defaults
(``torchrl_elm.config.PRESETS["atari"]``):
``grayscale``, ``image_size=84``, ``frame_stack=4``. ALE ids (``ALE/Pong-v5``) need ``ale_py``
(``pip install 'torchrl_elm[atari]'``); they are made with ``frameskip=1``, the preset skipping.

Examples:
    >>> import gymnasium
    >>> env = atari_wrappers(gymnasium.make("CartPole-v1"))
    >>> _, info = env.reset(seed=0)
    >>> _, reward, _, _, info = env.step(0)
    >>> float(reward), info["end_of_life"]
    (1.0, array([False]))
"""

from __future__ import annotations

import importlib.util
from typing import Any

import gymnasium
import numpy as np

from torchrl_elm.config import ConfigError, TrainConfig

END_OF_LIFE = "end_of_life"
"""The info key (and TorchRL key under ``next``) of the end-of-life signal."""


class NoopReset(gymnasium.Wrapper):
    """Takes a random number (0 to ``noop_max``) of no-op steps after every reset.

    The count comes from the env's ``np_random``, so ``reset(seed=s)`` replays the same start.
    An episode that ends during the no-ops is reset again.

    Examples:
        >>> env = NoopReset(gymnasium.make("CartPole-v1"), noop_max=3)
        >>> obs, _ = env.reset(seed=1)
        >>> obs.shape
        (4,)
    """

    def __init__(self, env: gymnasium.Env, *, noop_max: int = 30, noop_action: int = 0) -> None:
        super().__init__(env)
        self.noop_max, self.noop_action = noop_max, noop_action

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        for _ in range(int(self.np_random.integers(0, self.noop_max + 1))):
            obs, _, terminated, truncated, info = self.env.step(self.noop_action)
            if terminated or truncated:
                obs, info = self.env.reset()
        return obs, info


class EndOfLife(gymnasium.Wrapper):
    """Adds ``info["end_of_life"]``: the episode terminated, or ``info["lives"]`` went down.

    The flag is a ``(1,)`` bool array, shaped like TorchRL's ``terminated``.

    Examples:
        >>> env = EndOfLife(gymnasium.make("CartPole-v1"))
        >>> _ = env.reset(seed=0)
        >>> env.step(0)[-1]["end_of_life"]
        array([False])
    """

    def __init__(self, env: gymnasium.Env) -> None:
        super().__init__(env)
        self.lives: int | None = None

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.lives = info.get("lives")
        return obs, {**info, END_OF_LIFE: np.zeros(1, bool)}

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        lives = info.get("lives")
        lost = lives is not None and self.lives is not None and lives < self.lives
        self.lives = lives
        return obs, reward, terminated, truncated, {**info, END_OF_LIFE: np.array([terminated or lost])}


def atari_wrappers(env: gymnasium.Env, *, clip_rewards: bool = True) -> gymnasium.Env:
    """``env`` with the preset's env-side steps: no-op reset, frame skip 4, reward sign, end of life.

    Args:
        env: the made env.
        clip_rewards: clip rewards to their sign (training); False keeps them (evaluation).
    """
    env = NoopReset(env, noop_max=30)
    env = gymnasium.wrappers.MaxAndSkipObservation(env, skip=4)
    if clip_rewards:
        env = gymnasium.wrappers.TransformReward(env, np.sign)
    return EndOfLife(env)


def is_ale_id(env_id: str) -> bool:
    """Whether ``env_id`` is an Atari (ALE) id, ``ALE/Pong-v5`` or ``ale_py:ALE/Pong-v5``.

    Examples:
        >>> is_ale_id("ale_py:ALE/Pong-v5"), is_ale_id("CartPole-v1")
        (True, False)
    """
    return env_id.split(":", 1)[-1].startswith("ALE/")


def check_atari_id(cfg: TrainConfig) -> None:
    """Raises a ConfigError naming the extra when ``cfg.env`` is an ALE id and ``ale_py`` is missing.

    Imports ``ale_py`` (which registers the ``ALE/`` ids with Gymnasium) when it is there.

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> check_atari_id(load_config(env="CartPole-v1"))
    """
    if not is_ale_id(cfg.env):
        return
    if importlib.util.find_spec("ale_py") is None:
        raise ConfigError(f"env {cfg.env!r} is an Atari (ALE) id and needs ale_py: "
                          "pip install 'torchrl_elm[atari]'")
    import ale_py

    gymnasium.register_envs(ale_py)
