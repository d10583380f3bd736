"""The typed configuration of one training run, with YAML files and ``--set KEY=VALUE`` overrides."""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args, get_origin, get_type_hints

import torch
import yaml

from torchrl_elm.config_files import read_config_file, yaml_problem
from torchrl_elm.env_specs import scored_env_kwargs
from torchrl_elm.errors import ConfigError
from torchrl_elm.models import MODELS
from torchrl_elm.safe_yaml import load_yaml

LoggerName = Literal["csv", "tensorboard", "wandb", "none"]
PresetName = Literal["none", "atari"]
PRESETS: dict[str, dict[str, Any]] = {
    "none": {},
    "atari": {"grayscale": True, "image_size": 84, "frame_stack": 4},
}
"""Config values a ``preset`` sets in :func:`load_config` unless the file, a flag or ``--set`` gives
them (the atari preset's env-side steps are in :mod:`torchrl_elm.atari`)."""


@dataclass
class TrainConfig:
    """Everything a training run reads (closed-form ELM Q-learning or the DQN baseline); one line per field."""

    env: str = "torchrl_elm/Maze-v0"
    """Gymnasium id (``module:EnvId`` works too); ids of this project's ``envs`` need no prefix."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments of ``gymnasium.make`` (difficulty knobs)."""
    eval_env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Entries that replace ``env_kwargs``' in the envs a run is scored on (its evaluations, videos,
    ``torchrl-elm eval``, Q* probes): train on a start distribution, score on the task
    (:meth:`env_kwargs_for`)."""
    env_wrappers: list[Any] = field(default_factory=list)
    """Gymnasium wrappers applied in order to the made env: import paths (``module.path:Class`` or
    ``module.path.Class``, a ``gymnasium.Wrapper`` or a callable env -> env), or
    ``{"wrapper": path, "kwargs": {...}}``."""
    preset: PresetName = "none"
    """``atari``: TorchRL's DQN Atari preprocessing (no-op reset, frame skip 4, reward sign,
    end-of-life bootstrapping; grayscale 84 × 84 images, 4 stacked frames unless set otherwise)."""
    from_pixels: bool = False
    """Observe ``env.render()`` instead of the env's own observation (for vector-state envs, and
    envs whose observation TorchRL cannot convert, e.g. a ``Text`` space: then only the frames)."""
    obs_key: str | None = None
    """Observation key the encoder reads; None picks ``pixels`` or ``observation``."""
    image_size: int = 32
    """Pixel observations are resized to ``image_size`` × ``image_size``."""
    grayscale: bool = False
    """Convert pixel observations to one channel."""
    median_color_distance: bool = False
    """Replace every frame by one channel, each pixel's colour distance from the frame's median
    colour (:class:`~torchrl_elm.transforms.MedianColorDistance`, before resizing): an object darker
    or brighter than its background then looks the same to random features (object sorting:
    recipes/README.md, *A silhouette for the global features*)."""
    blur_sigma: float | None = None
    """Blur pixel observations (after resizing) with a Gaussian of this many pixels
    (:class:`~torchrl_elm.transforms.GaussianBlur`); None: no blur. Random features of blurred
    frames vary smoothly with where things are (the arm: recipes/README.md, *Blurred frames*)."""
    frame_stack: int = 1
    """Number of stacked frames (CatFrames) for tasks where history matters."""
    discretize: int | None = None
    """Bins per dimension for continuous (Box) actions, TorchRL's ActionDiscretizer: a d-dimensional
    action becomes one set of ``discretize ** d`` joint actions (at most 4096)."""

    model: str = "helm"
    """Feature extractor, a name in :data:`torchrl_elm.models.MODELS`: ``elm`` (random features),
    ``helm``, ``lrf`` or ``chelm``; or ``dqn``, the gradient-trained baseline (TorchRL's DQNLoss)."""
    model_kwargs: dict[str, Any] = field(default_factory=dict)
    """Constructor arguments of the encoder, or of the DQN's network (``channels``, ``kernel_sizes``,
    ``strides``, ``hidden``), overriding the per-model defaults."""
    standardize: bool | None = None
    """Standardise every input element (pixel or state entry) by the warm-up frames' mean and std;
    None: the model's default (:attr:`~torchrl_elm.models.ModelSpec.standardize`: yes for every
    model but ``kpelm``, and for ``chelm`` only with its random conv trunk: a pre-trained
    ``model_kwargs.trunk`` reads raw pixels, and ``model_kwargs.keypoints`` z-scores each image)."""
    encoder_fit_frames: int = 4000
    """Random frames the learned encoders (helm, chelm) are fitted on before Q-learning (at most
    ``init_random_frames`` are collected; 1,000 left H-ELM's autoencoders too poor on the maze)."""

    ridge: float = 1e-3
    """Ridge λ of the head, relative to the normalised Gram matrix G/n."""
    prior: bool = False
    """Solve towards the previous β (LS-DQN prior) instead of 0."""
    gamma: float = 0.95
    """Discount factor (0 for bandit-like tasks)."""
    double_dqn: bool = False
    """Double-Q targets (``model: dqn``; the ELM models sync their target head after every solve,
    so there the online and target heads agree and it is an error)."""
    advantage_learning: float = 0.0
    """α in [0, 1) of advantage learning for the ELM models: each fitted-Q target loses
    α·(max_b Q(s, b) − Q(s, a)), widening the action gap (Bellemare et al. 2016). 0: Q-learning
    (the only value ``model: dqn`` takes)."""
    n_steps: int = 1
    """n-step returns: each stored transition sums the next ``n_steps`` rewards and bootstraps
    from the state ``n_steps`` on (fewer where the episode or the batch ends), for every model
    (TorchRL's ``MultiStep``, :mod:`torchrl_elm.n_step`). 1: one-step TD targets."""
    loss_mode: Literal["fitted_q", "online"] = "fitted_q"
    """Fitted-Q over the replay at every solve, or online with decayed statistics."""
    bellman_iterations: int = 10
    """Fitted-Q rounds per solve (at most, with ``bellman_tol``)."""
    bellman_tol: float | None = None
    """Stop a solve's fitted-Q rounds once one moves β by less than this fraction of its norm;
    None always runs ``bellman_iterations``. Long runs with a large replay need few rounds."""
    decay: float = 0.99
    """Statistics decay per solve in online mode."""
    solve_sample_size: int | None = None
    """Transitions sampled from the replay per solve; None uses the whole replay."""

    lr: float = 5e-4
    """Adam learning rate (``model: dqn``)."""
    batch_size: int = 64
    """Transitions sampled from the replay per gradient step (``model: dqn``)."""
    updates_per_batch: int = 50
    """Gradient steps after every collected batch of ``frames_per_batch`` frames (``model: dqn``)."""
    target_update_interval: int = 250
    """Gradient steps between two copies of the value network into its target (TorchRL's
    ``HardUpdate``; ``model: dqn``)."""
    target_tau: float | None = None
    """Polyak rate of a soft target update after every gradient step instead (TorchRL's
    ``SoftUpdate``; ``model: dqn``); None uses ``target_update_interval``."""
    max_grad_norm: float | None = 10.0
    """Gradient-norm clip of each step (``model: dqn``); None does not clip."""
    td_loss: Literal["l2", "smooth_l1"] = "l2"
    """DQNLoss's loss function (``model: dqn``)."""

    frames: int = 20_000
    """Total environment frames of training."""
    frames_per_batch: int = 500
    """Frames collected between two solves (a multiple of ``num_envs``)."""
    num_envs: int = 1
    """Envs stepped together (one Gymnasium vector env): the policy and the encoder run once per
    batch of ``num_envs`` observations, and evaluations play all their episodes at once. ε still
    decays per frame, so frame counts stay comparable across ``num_envs``."""
    collectors: int = 1
    """Collector processes stepping envs in parallel (TorchRL's ``MultiSyncCollector``), each with
    its own ``num_envs`` envs; a batch is still ``frames_per_batch`` frames in all, split evenly
    across them (so a multiple of ``num_envs × collectors``), and the workers get β (or the
    network) and ε after every update. A run with ``collectors > 1`` writes no periodic
    checkpoints and cannot be resumed (its envs live in the workers)."""
    init_random_frames: int = 4000
    """Frames of the uniform random policy before the first solve (the standardisation's and the
    encoder fit's data; the recipes of recognition tasks need only 500)."""
    buffer_size: int = 100_000
    """Replay buffer capacity in transitions."""
    replay_storage: Literal["memory", "memmap"] = "memory"
    """``memmap``: the replay is kept in memory-mapped files (TorchRL's ``LazyMemmapStorage``),
    so it may be larger than RAM; ``memory``: in RAM. The learning is the same (see
    :mod:`torchrl_elm.replay_storage`)."""
    replay_dir: str | None = None
    """Folder of a ``memmap`` replay's files (a fresh ``torchrl_elm-replay-*`` folder inside it per
    run, deleted when the run's process ends); None uses the system temp folder (``$TMPDIR``)."""
    eps_start: float = 1.0
    """Initial ε of ε-greedy exploration."""
    eps_end: float = 0.05
    """Final ε."""
    eps_frames: int = 10_000
    """Frames over which ε decays linearly."""

    eval_interval: int = 2000
    """Frames between greedy evaluations."""
    eval_first: int | None = None
    """First evaluation at this many frames, then at doubling counts up to ``eval_interval``, then
    every ``eval_interval`` (a geometric start: 250 → 250, 500, 1000, 2000, 4000 … with an
    interval of 2000); None evaluates every ``eval_interval`` from the start. Evaluations fall on
    the first batch boundary at or after each point."""
    eval_episodes: int = 10
    """Greedy episodes per evaluation, on seeds disjoint from training."""
    eval_fresh_seeds: bool = False
    """Each periodic evaluation plays starts no earlier evaluation played; False replays the
    first evaluation's seeds every time (consecutive passes of ``stop_streak`` then test the same
    starts again, which a policy that solves those particular starts passes by chance)."""
    threshold: float | None = None
    """Mean evaluation return counted as solved; None uses the env's ``reward_threshold``."""
    stop_on_solve: bool = False
    """Stop training once ``stop_streak`` consecutive evaluations reach the threshold."""
    stop_streak: int = 1
    """Consecutive evaluations at or above the threshold that stop a ``stop_on_solve`` run (the
    time to threshold is still the first of them): more than 1 guards against stopping on one
    lucky evaluation."""

    seed: int = 0
    """Seed of the env, the encoder's random weights and exploration."""
    device: Literal["cpu", "cuda"] = "cpu"
    """Device of the encoder, head and solve."""
    logger: LoggerName = "csv"
    """TorchRL logger backend."""
    wandb_project: str | None = None
    """W&B project; None uses ``WANDB_PROJECT`` or ``torchrl_elm``."""
    wandb_entity: str | None = None
    """W&B entity (user or team); None uses W&B's default for the logged-in user."""
    wandb_group: str | None = None
    """W&B run group (e.g. one per experiment, its seeds inside)."""
    tags: list[str] = field(default_factory=list)
    """W&B run tags."""
    out: str | None = None
    """Output folder; None uses ``runs/<env>-<model>-s<seed>``."""
    progress: bool = True
    """Show a tqdm progress bar."""
    threads: int | None = 1
    """torch intra-op threads (1 avoids OpenMP oversubscription on shared CPUs); None keeps torch's."""
    checkpoint_every: int = 20
    """Solves between two checkpoints of the unfinished run (what ``train --resume`` continues
    from); 0 writes none, though SIGINT / SIGTERM still checkpoint before the run exits."""
    dist_timeout_s: float = 60.0
    """Seconds a rank of a data-parallel run (``torchrun ... -m torchrl_elm train``) waits in a
    collective before the run ends with an error naming it: longer than rank 0's slowest
    evaluation, which the other ranks wait for."""

    def __post_init__(self) -> None:
        validate(self)

    def output_dir(self) -> Path:
        """The run folder (``out`` or a name built from env, model and seed)."""
        if self.out:
            return Path(self.out)
        name = re.sub(r"[^A-Za-z0-9_.-]+", "_", self.env.split(":")[-1].split("/")[-1])
        return Path("runs") / f"{name}-{self.model}-s{self.seed}"

    def env_kwargs_for(self, *, evaluation: bool) -> dict[str, Any]:
        """The ``gymnasium.make`` keyword arguments of the training envs, or of the envs evaluations score.

        Examples:
            >>> cfg = load_config(env="torchrl_elm/SlidePuzzle-v0", overrides=[
            ...     "env_kwargs.min_scramble_depth=1", "eval_env_kwargs.min_scramble_depth=null"])
            >>> cfg.env_kwargs_for(evaluation=False), cfg.env_kwargs_for(evaluation=True)
            ({'min_scramble_depth': 1}, {'min_scramble_depth': None})
        """
        return scored_env_kwargs(self.env_kwargs, self.eval_env_kwargs) if evaluation else dict(self.env_kwargs)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _fields() -> dict[str, Any]:
    return get_type_hints(TrainConfig)


def _check_type(name: str, value: Any, hint: Any) -> Any:
    """Coerces YAML/CLI values to the field's type or raises a ConfigError naming the field."""
    origin, args = get_origin(hint), get_args(hint)
    if origin is Literal:
        if value not in args:
            raise ConfigError(f"{name} must be one of {list(args)}, got {value!r}")
        return value
    if args and type(None) in args:  # Optional[X]
        if value is None or (isinstance(value, str) and value.lower() in ("none", "null")):
            return None
        try:
            return _check_type(name, value, next(a for a in args if a is not type(None)))
        except ConfigError as err:  # "standardize must be true or false or null, got 'maybe'"
            message = str(err)
            if message.startswith(f"{name} must be "):  # not an item's error, "tags[0] must be ..."
                message = message.replace(", got ", " or null, got ", 1)
            raise ConfigError(message) from None
    if hint is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{name} must be true or false, got {value!r}")
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{name} must be an integer, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, str):  # YAML 1.1 reads "1e-3" (no dot) as a string
            try:
                value = float(value)
            except ValueError:
                pass
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ConfigError(f"{name} must be a finite number, got {value!r}")
        return float(value)
    if hint is str:
        if isinstance(value, os.PathLike):  # out=Path("runs/x"), as Agent.load and resume take
            value = os.fspath(value)
        if not isinstance(value, str):
            raise ConfigError(f"{name} must be a string, got {value!r}")
        return value
    if origin is list:
        if not isinstance(value, list):
            raise ConfigError(f"{name} must be a list, got {value!r}")
        return [_check_type(f"{name}[{i}]", item, args[0]) for i, item in enumerate(value)] if args else value
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{name} must be a mapping, got {value!r}")
        bad = [k for k in value if not isinstance(k, str)]
        if bad:
            raise ConfigError(f"{name} keys must be strings, got {bad[0]!r}")
        return value
    return value


def validate(cfg: TrainConfig) -> None:
    """Checks types and ranges of every field; raises ConfigError naming the first bad one."""
    for name, hint in _fields().items():
        setattr(cfg, name, _check_type(name, getattr(cfg, name), hint))
    if cfg.model not in MODELS:
        close = difflib.get_close_matches(cfg.model, list(MODELS), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(f"model must be one of {list(MODELS)}, got {cfg.model!r}{hint}")
    _check_model_specific(cfg)
    positive = ("image_size", "frame_stack", "frames", "frames_per_batch", "num_envs", "collectors",
                "buffer_size", "eps_frames", "eval_interval", "eval_episodes", "bellman_iterations", "stop_streak",
                "batch_size", "updates_per_batch", "target_update_interval", "n_steps")
    for name in positive:
        if getattr(cfg, name) < 1:
            raise ConfigError(f"{name} must be >= 1, got {getattr(cfg, name)!r}")
    for name in ("init_random_frames", "encoder_fit_frames", "checkpoint_every"):
        if getattr(cfg, name) < 0:
            raise ConfigError(f"{name} must be >= 0, got {getattr(cfg, name)!r}")
    if not 0 <= cfg.seed < 2**32:
        raise ConfigError(f"seed must be in [0, 2**32), got {cfg.seed!r}")
    if cfg.ridge <= 0:
        raise ConfigError(f"ridge must be > 0, got {cfg.ridge!r}")
    if cfg.blur_sigma is not None and not 0 < cfg.blur_sigma < math.inf:
        raise ConfigError(f"blur_sigma must be a positive number of pixels or None, got {cfg.blur_sigma!r}")
    if not 0 <= cfg.gamma <= 1:
        raise ConfigError(f"gamma must be in [0, 1], got {cfg.gamma!r}")
    if not 0 <= cfg.advantage_learning < 1:
        raise ConfigError(f"advantage_learning must be in [0, 1), got {cfg.advantage_learning!r}")
    if not 0 < cfg.decay <= 1:
        raise ConfigError(f"decay must be in (0, 1], got {cfg.decay!r}")
    for name in ("eps_start", "eps_end"):
        if not 0 <= getattr(cfg, name) <= 1:
            raise ConfigError(f"{name} must be in [0, 1], got {getattr(cfg, name)!r}")
    if cfg.discretize is not None and cfg.discretize < 2:
        raise ConfigError(f"discretize must be >= 2 bins, got {cfg.discretize!r}")
    if cfg.threads is not None and cfg.threads < 1:
        raise ConfigError(f"threads must be >= 1, got {cfg.threads!r}")
    if cfg.device == "cuda" and not torch.cuda.is_available():
        raise ConfigError("device 'cuda' requested but torch.cuda.is_available() is False")
    share = cfg.num_envs * cfg.collectors
    if cfg.frames_per_batch % share:
        what = f"num_envs={cfg.num_envs}" if cfg.collectors == 1 else f"num_envs × collectors = {share}"
        raise ConfigError(f"frames_per_batch={cfg.frames_per_batch} must be a multiple of {what} "
                          "(every env steps the same number of times per batch)")
    steps_per_batch = cfg.frames_per_batch // share
    if cfg.n_steps > steps_per_batch:
        raise ConfigError(f"n_steps={cfg.n_steps} must be <= the steps each env takes per batch "
                          f"(frames_per_batch / {share} = {steps_per_batch}): a window ends with its batch")
    if cfg.n_steps > 1 and cfg.gamma == 0:
        raise ConfigError(f"n_steps={cfg.n_steps} needs gamma > 0 (gamma 0 bootstraps nothing to look ahead for)")
    if cfg.bellman_tol is not None and not 0 < cfg.bellman_tol < 1:
        raise ConfigError(f"bellman_tol must be in (0, 1), got {cfg.bellman_tol!r}")
    if cfg.eval_first is not None and cfg.eval_first < 1:
        raise ConfigError(f"eval_first must be >= 1 or None, got {cfg.eval_first!r}")
    if cfg.dist_timeout_s <= 0:
        raise ConfigError(f"dist_timeout_s must be > 0, got {cfg.dist_timeout_s!r}")
    if cfg.lr <= 0:
        raise ConfigError(f"lr must be > 0, got {cfg.lr!r}")
    if cfg.target_tau is not None and not 0 < cfg.target_tau <= 1:
        raise ConfigError(f"target_tau must be in (0, 1], got {cfg.target_tau!r}")
    if cfg.max_grad_norm is not None and cfg.max_grad_norm <= 0:
        raise ConfigError(f"max_grad_norm must be > 0 or None, got {cfg.max_grad_norm!r}")
    if cfg.solve_sample_size is not None and cfg.solve_sample_size < 1:
        raise ConfigError(f"solve_sample_size must be >= 1, got {cfg.solve_sample_size!r}")
    for i, entry in enumerate(cfg.env_wrappers):
        _check_wrapper_entry(f"env_wrappers[{i}]", entry)
    if cfg.replay_dir is not None:
        _check_replay_dir(cfg)


def _check_model_specific(cfg: TrainConfig) -> None:
    """A setting one kind of model would silently ignore is an error for the other kind."""
    if MODELS[cfg.model].gradient:
        if cfg.advantage_learning:
            raise ConfigError(f"advantage_learning={cfg.advantage_learning!r} is for the ELM models, got model "
                              f"{cfg.model!r} (TorchRL's DQNLoss has no advantage-learning term): set it to 0")
    elif cfg.double_dqn:
        raise ConfigError(f"double_dqn is for model 'dqn', got it with model {cfg.model!r}: the closed-form models "
                          "sync their target head after every solve, so double-Q targets equal the plain ones")


def _check_replay_dir(cfg: TrainConfig) -> None:
    """``replay_dir`` needs a memmap replay and a folder this process can create files in."""
    if cfg.replay_storage != "memmap":
        raise ConfigError(f"replay_dir is for replay_storage 'memmap', got replay_storage {cfg.replay_storage!r}")
    path = Path(cfg.replay_dir)
    existing = next(p for p in (path, *path.parents) if p.exists())
    if not existing.is_dir():
        raise ConfigError(f"replay_dir must be a folder, got {cfg.replay_dir!r} ({existing} is a file)")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ConfigError(f"replay_dir must be writable, got {cfg.replay_dir!r} ({existing} is read-only)")


def _check_wrapper_entry(name: str, entry: Any) -> None:
    """An ``env_wrappers`` entry is an import path or ``{"wrapper": path, "kwargs": {...}}``."""
    if isinstance(entry, str):
        return
    if not isinstance(entry, dict) or not isinstance(entry.get("wrapper"), str):
        raise ConfigError(f"{name} must be an import path or {{'wrapper': 'module:Class', 'kwargs': {{...}}}}, "
                          f"got {entry!r}")
    extra = set(entry) - {"wrapper", "kwargs"}
    if extra:
        raise ConfigError(f"{name} has unknown keys {sorted(extra)}; expected 'wrapper' and 'kwargs'")
    if not isinstance(entry.get("kwargs", {}), dict):
        raise ConfigError(f"{name}.kwargs must be a mapping, got {entry['kwargs']!r}")


def _unknown_key(key: Any) -> ConfigError:
    if not isinstance(key, str):
        return ConfigError(f"config keys must be strings, got {key!r}")
    close = difflib.get_close_matches(key, list(_fields()), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return ConfigError(f"unknown config key {key!r}{hint}")


def parse_override(item: str) -> tuple[list[str], Any]:
    """Parses ``KEY=VALUE`` (``KEY`` may be dotted into a dict field); VALUE is read as YAML."""
    if "=" not in item:
        raise ConfigError(f"--set expects KEY=VALUE, got {item!r}")
    key, raw = item.split("=", 1)
    path = key.strip().split(".")
    if path[0] not in _fields():
        raise _unknown_key(path[0])
    if len(path) > 1 and get_origin(_fields()[path[0]]) is not dict:
        raise ConfigError(f"{path[0]} is not a mapping; cannot set {key!r}")
    try:
        value = load_yaml(raw) if raw.strip() else None
    except yaml.YAMLError as err:
        raise ConfigError(f"cannot parse the value of {key!r}: {yaml_problem(err)}") from err
    return path, value


def load_config(
    path: str | Path | None = None,
    overrides: list[str] | tuple[str, ...] = (),
    **values: Any,
) -> TrainConfig:
    """Builds a TrainConfig from a YAML file (its ``extends`` chain applied, relative paths resolved:
    :mod:`torchrl_elm.config_files`), keyword values, then ``KEY=VALUE`` overrides.

    Examples:
        >>> load_config(overrides=["model=elm", "model_kwargs.num_features=64"]).model_kwargs
        {'num_features': 64}
    """
    data: dict[str, Any] = dict(read_config_file(path)) if path is not None else {}
    data.update({k: v for k, v in values.items() if v is not None})
    for item in overrides:
        keys, value = parse_override(item)
        if len(keys) == 1:
            data[keys[0]] = value
        else:
            target = data.setdefault(keys[0], {})
            if not isinstance(target, dict):
                raise ConfigError(f"{keys[0]} must be a mapping, got {target!r}")
            for k in keys[1:-1]:
                target = target.setdefault(k, {})
            target[keys[-1]] = value
    for key in data:
        if key not in _fields():
            raise _unknown_key(key)
    preset = data.get("preset")
    defaults = PRESETS.get(preset, {}) if isinstance(preset, str) else {}  # a bad preset fails in validate
    return TrainConfig(**{**defaults, **data})


def replace_config(cfg: TrainConfig, **values: Any) -> TrainConfig:
    """A copy of ``cfg`` with ``values`` (None is a value here), validated; an unknown key is a ConfigError.

    Examples:
        >>> replace_config(load_config(), frames=500, threshold=None).frames
        500
    """
    for key in values:
        if key not in _fields():
            raise _unknown_key(key)
    return dataclasses.replace(cfg, **values)


def save_config(cfg: TrainConfig, path: str | Path) -> None:
    """Writes the fully resolved config as YAML."""
    Path(path).write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
