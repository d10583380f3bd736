"""An agent object with Stable-Baselines3's habits: build it, ``learn``, ``predict``, ``evaluate``, ``save``, ``load``.

:class:`Agent` keeps one :class:`~torchrl_elm.train.TrainingSession` alive, so a second
``learn`` goes on where the first stopped (same replay, β or network, ε, frame counter and logs)
instead of starting again; each ``learn`` ends with the run folder written, as ``torchrl-elm
train`` writes it (the CLI trains through this class). ``predict`` takes raw observations, as
``gymnasium.make(env_id).reset()`` returns them, and applies the run's own TorchRL transforms.

Examples:
    >>> agent = Agent("cartpole_elm", frames=1000, out="/tmp/cartpole", progress=False)  # doctest: +SKIP
    >>> agent.learn().learn(500).summary["frames"]  # doctest: +SKIP
    1500
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import Categorical, TensorDictReplayBuffer
from torchrl.envs import ExplorationType, set_exploration_type

from torchrl_elm.agent_io import evaluate_agent, load_agent
from torchrl_elm.atomic_files import write_text_atomic
from torchrl_elm.checkpoint import save_checkpoint
from torchrl_elm.config import TrainConfig, load_config, replace_config, save_config
from torchrl_elm.errors import TrainingFailed, TrainingInterrupted
from torchrl_elm.learners.saved_agent import agent_state
from torchrl_elm.pipeline import DQNAgent, ELMAgent, make_env
from torchrl_elm.recipes import config_file
from torchrl_elm.run_folder import CONFIG_NAME, SUMMARY_NAME
from torchrl_elm.train import TrainingSession, resume_config


def agent_config(source: TrainConfig | str | Path | None = None, **overrides: Any) -> TrainConfig:
    """The TrainConfig of a config, a YAML path or a shipped recipe's name, then ``overrides``.

    Unlike the CLI's ``train``, no source means the bare defaults (as an SB3 model's
    constructor), not the recipe of the env and model: name the recipe to get it.

    Examples:
        >>> agent_config("cartpole_elm", frames=3000).frames
        3000
        >>> agent_config(env="CartPole-v1", model="elm").model
        'elm'
    """
    if isinstance(source, TrainConfig):
        return replace_config(source, **overrides)
    if source is not None and not isinstance(source, (str, Path)):
        raise TypeError(f"an Agent is built from a TrainConfig, a YAML path or a recipe name, got {source!r}")
    return replace_config(load_config(None if source is None else config_file(source)), **overrides)


class Agent:
    """A closed-form ELM (or DQN baseline) Q-learning agent, trained and used like a Stable-Baselines3 model.

    Args:
        config: a :class:`~torchrl_elm.config.TrainConfig`, a YAML file, or a recipe name
            (``"maze_helm"``, see ``torchrl-elm recipes``); None starts from the defaults.
        **overrides: any TrainConfig field, e.g. ``frames=3000, out="runs/cp"``.

    Everything that can reject the input (config, output folder, env, model) is checked here,
    before anything is written. ``predict`` returns ``(actions, None)`` like SB3's (the second
    item is SB3's recurrent state, which these agents do not have).

    Examples:
        >>> agent = Agent(env="CartPole-v1", model="elm", frames=600, out="/tmp/cp", progress=False)  # doctest: +SKIP
        >>> action, _ = agent.learn().predict(np.zeros(4, dtype=np.float32))  # doctest: +SKIP
        >>> agent.evaluate(episodes=3)["return_mean"]  # doctest: +SKIP
        9.3
    """

    def __init__(self, config: TrainConfig | str | Path | None = None, /, **overrides: Any) -> None:
        self._open(TrainingSession(agent_config(config, **overrides)))

    def _open(self, session: TrainingSession | None, cfg: TrainConfig | None = None,
              parts: ELMAgent | DQNAgent | None = None) -> None:
        self._session = session
        self.config: TrainConfig = session.cfg if session is not None else cfg
        """The run's config; after a ``learn``, ``frames`` is the budget trained so far (it grows with each call)."""
        self._parts = session.learner.agent if session is not None else parts
        self.summary: dict[str, Any] | None = None
        """The summary of the last ``learn`` (of the saved run, after :meth:`load`)."""
        self._trained = session is None
        self._first_budget = self.config.frames  # what a later learn() without frames trains more
        self._source: Path | None = None  # the folder a loaded agent came from
        self._why_not = "it was loaded from a saved run, which holds no replay: train a new Agent"
        self._observation_transforms = None

    @classmethod
    def resume(cls, out: str | Path, *, progress: bool | None = None) -> Agent:
        """The unfinished (interrupted or killed) run of run folder ``out``; ``learn()`` finishes it.

        Examples:
            >>> summary = Agent.resume("runs/maze").learn().summary  # doctest: +SKIP
        """
        agent = cls.__new__(cls)
        agent._open(TrainingSession(resume_config(out, progress=progress), resume=True))
        return agent

    @classmethod
    def load(cls, path: str | Path) -> Agent:
        """The agent of a run folder written by :meth:`save` or ``torchrl-elm train`` (or its ``checkpoint.pt``).

        It predicts and evaluates as the saved one did; it cannot ``learn`` (a finished run's
        checkpoint holds no replay).

        Raises:
            FileNotFoundError, CheckpointError: no checkpoint there, or not a torchrl_elm one.
        """
        cfg, parts = load_agent(path)
        agent = cls.__new__(cls)
        agent._open(None, cfg, parts)
        agent._source = Path(path)
        summary = Path(path) / SUMMARY_NAME
        agent.summary = json.loads(summary.read_text()) if summary.is_file() else None
        return agent

    # ------------------------------------------------------------------ training
    def learn(self, frames: int | None = None) -> Agent:
        """Trains, then writes the run folder (summary, config, checkpoint, logs); returns ``self``.

        The first call trains the config's ``frames`` (``frames`` replaces them); each later
        call trains ``frames`` (default: the config's first budget) more, with the same learner,
        replay, ε schedule, frame counter and logs. Frames are collected in whole batches of
        ``frames_per_batch``. A ``stop_on_solve`` run that stopped on its streak stops again at
        the next evaluation that passes.

        Raises:
            ValueError: ``frames`` is not a positive int.
            RuntimeError: the agent cannot train (loaded from a saved run, or its training failed).
            TrainingInterrupted, TrainingFailed: as :func:`torchrl_elm.train.train`.
        """
        if frames is not None and (isinstance(frames, bool) or not isinstance(frames, int) or frames < 1):
            raise ValueError(f"frames must be a positive int, got {frames!r}")
        if self._session is None:
            raise RuntimeError(f"this agent cannot learn: {self._why_not}")
        session = self._session
        try:
            self.summary = session.extend(frames or self._first_budget) if session.started else session.train(frames)
        except (TrainingFailed, TrainingInterrupted, KeyboardInterrupt) as err:
            session.close()
            self._session = None
            where = getattr(err, "resume_dir", None)
            self._why_not = (f"its training stopped ({type(err).__name__}); continue it with Agent.resume({where!r})"
                             if where else f"its training stopped ({type(err).__name__})")
            raise
        if not self._trained:
            self._first_budget, self._trained = session.cfg.frames, True
        self.config = session.cfg
        return self

    @property
    def frames(self) -> int | None:
        """Env frames trained so far (None for a loaded agent: see :attr:`summary`)."""
        return self._session.frames if self._session is not None else None

    @property
    def parts(self) -> ELMAgent | DQNAgent:
        """The TorchRL pieces: ``actor``, the ``greedy`` and exploring ``policy``, ``exploration``, ``loss``."""
        return self._parts

    @property
    def replay_buffer(self) -> TensorDictReplayBuffer | None:
        """The learner's TorchRL replay buffer (None once the training envs are closed, or after :meth:`load`)."""
        return self._session.learner.buffer if self._session is not None else None

    @property
    def out(self) -> Path:
        """The run folder ``learn`` writes."""
        return self.config.output_dir()

    def close(self) -> None:
        """Closes the training envs; the agent still predicts, evaluates and saves."""
        if self._session is not None:
            self._session.close()
            self._session = None
            self._why_not = "it was closed"

    def __enter__(self) -> Agent:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ using it
    def predict(self, obs: Any, deterministic: bool = True) -> tuple[np.ndarray, None]:
        """The actions for raw observations, one or a batch (a leading batch dim).

        ``obs`` is what the Gymnasium env gives under the run's observation key
        (``gymnasium.make(env_id).reset()[0]``: e.g. a uint8 ``(H, W, 3)`` image or a float
        vector; the ``render()`` frame for ``from_pixels``); the run's TorchRL transforms
        (ToTensorImage, GrayScale, Resize, GaussianBlur) are applied to it here.

        Args:
            obs: one observation, or a batch of them stacked on a leading dim.
            deterministic: the greedy action; False samples the ε-greedy policy at the current ε.

        Returns:
            ``(actions, None)``: the action indices (an int64 array of shape ``()`` or ``(batch,)``)
            and SB3's recurrent state, always None here.

        Raises:
            ValueError: an observation of the wrong shape (naming the shape expected), or a run
                with ``frame_stack > 1`` (a single raw frame does not carry the stack).
            RuntimeError: before the agent has learned.
        """
        if not self._trained:
            raise RuntimeError("the agent has not learned yet: call learn() first (or Agent.load a saved run)")
        key, spec, transforms = self._transforms()
        array = np.asarray(obs)
        shape = tuple(spec.shape)
        if array.shape == shape:
            batch = ()
        elif array.shape[1:] == shape and array.ndim == len(shape) + 1:
            batch = array.shape[:1]
        else:
            raise ValueError(f"observation of shape {array.shape} does not fit {self.config.env!r}: expected {shape} "
                             f"(one observation) or (batch, {', '.join(map(str, shape))})")
        td = TensorDict({key: torch.as_tensor(array, dtype=spec.dtype)}, batch_size=batch, device=self.config.device)
        for transform in transforms:
            td = transform(td)
        policy = self._parts.greedy if deterministic else self._parts.policy
        mode = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
        with torch.no_grad(), set_exploration_type(mode):
            action = policy(td)["action"]
        if not isinstance(self._parts.actor.spec["action"], Categorical):  # one-hot actions
            action = action.to(torch.int64).argmax(-1)
        return action.cpu().numpy(), None

    def _transforms(self):
        """The observation key, its raw spec and the run's transforms that read it (from ``make_env``)."""
        if self._observation_transforms is None:
            cfg = self.config
            if cfg.frame_stack > 1:
                raise ValueError(f"predict takes single raw observations; this run stacks frame_stack={cfg.frame_stack} "
                                 "frames, which one observation does not carry")
            env = make_env(cfg, seed=cfg.seed)
            key = self._parts.obs_key
            transforms = [t for t in env.transform if key in t.in_keys]
            self._observation_transforms = (key, env.base_env.observation_spec[key].clone(), transforms)
            env.close()
        return self._observation_transforms

    def evaluate(self, episodes: int | None = None, *, video: str | None = None) -> dict[str, Any]:
        """Greedy episodes on the run's final (held-out) seeds: the dict ``torchrl-elm eval`` prints.

        Examples:
            >>> Agent.load("runs/maze").evaluate(episodes=5)["episodes"]  # doctest: +SKIP
            5
        """
        return evaluate_agent(self.config, self._parts, episodes=episodes, video=video,
                              name=str(self._source or self.out))

    def save(self, path: str | Path) -> Path:
        """Writes ``checkpoint.pt``, ``config.yaml`` (and ``summary.json``) into folder ``path``; returns it.

        :meth:`load` and ``torchrl-elm eval --checkpoint`` read it back.
        """
        folder = Path(path)
        folder.mkdir(parents=True, exist_ok=True)
        parts = self._parts
        save_checkpoint(folder, {"config": self.config.to_dict(), **agent_state(parts),
                                 "frames": self.frames if self.frames is not None else (self.summary or {}).get("frames")})
        save_config(self.config, folder / CONFIG_NAME)
        if self.summary is not None:
            write_text_atomic(folder / SUMMARY_NAME, json.dumps(self.summary, indent=2))
        return folder
