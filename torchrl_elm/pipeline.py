"""Builds the TorchRL pieces of a run from a TrainConfig: env + transforms, encoder (or the DQN's
network), actor, loss."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import gymnasium
import numpy as np
import torch
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from tensordict.nn import TensorDictSequential
from tensordict.utils import NestedKey
from torchrl.data import Categorical, OneHot, Unbounded
from torchrl.envs import (
    CatFrames,
    Compose,
    EnvBase,
    GrayScale,
    GymWrapper,
    RenameTransform,
    RewardSum,
    SerialEnv,
    StepCounter,
    ToTensorImage,
    Transform,
    TransformedEnv,
)
from torchrl.envs.libs.gym import default_info_dict_reader
from torchrl.modules import EGreedyModule, QValueActor
from torchrl.objectives import DQNLoss

from torchrl_elm.action_product import ProductActionDiscretizer, joint_action_count
from torchrl_elm.atari import END_OF_LIFE
from torchrl_elm.config import ConfigError, TrainConfig
from torchrl_elm.distributed import is_distributed
from torchrl_elm.env_specs import import_project_envs
from torchrl_elm.env_wrappers import make_gym_env
from torchrl_elm.models import MODELS
from torchrl_elm.modules import FeatureModule, LstsqHead, QNetwork, Standardized
from torchrl_elm.objectives import LstsqQLoss
from torchrl_elm.transforms import GaussianBlur, MedianColorDistance, Resize


@contextmanager
def _env_errors(cfg: TrainConfig, *, evaluation: bool = False) -> Iterator[None]:
    """Turns Gymnasium's rejection of the env id or its kwargs into a ConfigError naming them."""
    try:
        yield
    except (gymnasium.error.NameNotFound, gymnasium.error.NamespaceNotFound) as err:
        raise ConfigError(f"unknown or unusable env id {cfg.env!r}: {str(err).rstrip('.')}; an env registered by a "
                          "package is made as 'module:EnvId' (Gymnasium imports module first), e.g. "
                          "'ale_py:ALE/Pong-v5'") from err
    except gymnasium.error.Error as err:
        raise ConfigError(f"unknown or unusable env id {cfg.env!r}: {err}") from err
    except TypeError as err:
        if evaluation and cfg.eval_env_kwargs:
            raise ConfigError(f"bad eval_env_kwargs {cfg.eval_env_kwargs!r} for {cfg.env!r} (its evaluation envs are "
                              f"made with {cfg.env_kwargs_for(evaluation=True)!r}): {err}") from err
        raise ConfigError(f"bad env_kwargs {cfg.env_kwargs!r} for {cfg.env!r}: {err}") from err


def _base_env(cfg: TrainConfig, num_envs: int = 1, *, evaluation: bool = False) -> EnvBase:
    """The Gymnasium env (:func:`~torchrl_elm.env_wrappers.make_gym_env`: made, preset, wrapped) as
    a TorchRL env: one ``GymWrapper``, or ``num_envs`` stepped together.

    Several envs are one Gymnasium ``SyncVectorEnv`` (same-step auto-reset, so the terminal
    observation of an episode is kept) behind one ``GymWrapper``: the transforms, the policy and
    the encoder then see one ``(num_envs, ...)`` batch per step. An image observation keeps the
    key a single ``GymEnv`` gives it (``pixels``). Envs observed through ``from_pixels`` are
    batched with TorchRL's ``SerialEnv`` instead.
    """
    import_project_envs(cfg.env)
    if num_envs > 1 and cfg.from_pixels:
        return SerialEnv(num_envs, partial(_base_env, cfg, evaluation=evaluation))
    probe = _probe(cfg)
    with _env_errors(cfg, evaluation=evaluation):
        if num_envs > 1:
            vector = SyncVectorEnv([partial(_sub_env, cfg, evaluation)] * num_envs,
                                   autoreset_mode=AutoresetMode.SAME_STEP)
            # GymWrapper checks a vector env's specs with a random rollout of the still unseeded
            # envs that stops at the first episode end: a number of torch draws that varies from
            # process to process. Kept out of the run's stream, equal seeds give equal runs.
            with torch.random.fork_rng(devices=[]):
                env = GymWrapper(vector)
        else:
            gym_env, rendered = make_gym_env(cfg, evaluation=evaluation)
            # an env observed through its render() alone already holds the frame as its observation
            env = GymWrapper(gym_env, from_pixels=cfg.from_pixels and not rendered, pixels_only=False)
    info_specs = {}
    if probe.reports_success:
        info_specs["is_success"] = Unbounded(env.batch_size, dtype=torch.bool)
    if cfg.preset == "atari":  # the loss bootstraps on it (see make_agent)
        info_specs[END_OF_LIFE] = Unbounded((*env.batch_size, 1), dtype=torch.bool)
    if info_specs:
        env.set_info_dict_reader(default_info_dict_reader(list(info_specs), spec=info_specs))
    if num_envs > 1 and probe.image_observation:
        env.append_transform(RenameTransform(["observation"], ["pixels"]))  # GymWrapper made it a TransformedEnv
    return env


def _sub_env(cfg: TrainConfig, evaluation: bool) -> gymnasium.Env:
    """One env of a ``SyncVectorEnv`` (a module-level function: the vector env pickles into a checkpoint)."""
    return make_gym_env(cfg, evaluation=evaluation)[0]


@dataclass
class _Probe:
    reports_success: bool
    image_observation: bool  # an RGB uint8 Box that TorchRL's GymWrapper names ``pixels``


def _probe(cfg: TrainConfig) -> _Probe:
    """What one reset of a throwaway env tells: ``is_success`` in its info, an image observation."""
    with _env_errors(cfg):
        probe, _ = make_gym_env(cfg)
    try:
        _, info = probe.reset(seed=0)
        space = probe.observation_space
        image = (isinstance(space, gymnasium.spaces.Box) and space.dtype == np.uint8 and space.shape[-1:] == (3,)
                 and len(space.shape) == 3 and bool((space.low == 0).all()) and bool((space.high == 255).all()))
        return _Probe("is_success" in info, image)
    finally:
        probe.close()


def observation_key(cfg: TrainConfig, env: EnvBase) -> str:
    """The configured observation key, or ``pixels`` / ``observation`` when unset."""
    keys = [k for k in env.observation_spec.keys(True, True) if k != "is_success"]
    if cfg.obs_key is not None:
        if cfg.obs_key not in keys:
            raise ConfigError(f"observation key {cfg.obs_key!r} does not exist; the env has {keys}")
        return cfg.obs_key
    for key in ("pixels", "observation"):
        if key in keys:
            return key
    raise ConfigError(f"cannot tell which observation to use among {keys}: pass --obs-key")


def image_transforms(cfg: TrainConfig, key: NestedKey, frame_shape: tuple[int, ...]) -> list[Transform]:
    """The transforms that turn uint8 ``(H, W, C)`` frames into the encoder's input, in order.

    ToTensorImage, GrayScale (``cfg.grayscale``), MedianColorDistance (``cfg.median_color_distance``),
    Resize (unless the frames already have ``cfg.image_size``), GaussianBlur (``cfg.blur_sigma``):
    what :func:`make_env` applies, and what a script that renders frames itself applies to see what
    training sees.

    Example:
        >>> from torchrl_elm.config import load_config
        >>> [type(t).__name__ for t in image_transforms(load_config(blur_sigma=2.0), "pixels", (64, 64, 3))]
        ['ToTensorImage', 'Resize', 'GaussianBlur']
    """
    transforms: list[Transform] = [ToTensorImage(in_keys=[key])]
    if cfg.grayscale:
        transforms.append(GrayScale(in_keys=[key]))
    if cfg.median_color_distance:
        transforms.append(MedianColorDistance(in_keys=[key]))
    if tuple(frame_shape[:2]) != (cfg.image_size, cfg.image_size):
        transforms.append(Resize(cfg.image_size, cfg.image_size, in_keys=[key]))
    if cfg.blur_sigma is not None:
        transforms.append(GaussianBlur(cfg.blur_sigma, in_keys=[key]))
    return transforms


def make_env(cfg: TrainConfig, *, seed: int, num_envs: int = 1, evaluation: bool = False) -> TransformedEnv:
    """GymWrapper + TorchRL transforms (images: :func:`image_transforms`, then CatFrames).

    A continuous ``Box`` action of any dimension becomes one discrete action set, the product of
    ``cfg.discretize`` bins per dimension (:class:`~torchrl_elm.action_product.ProductActionDiscretizer`).

    With ``num_envs > 1`` the env is batched (see :func:`_base_env`); ``env.set_seed(seed)``
    then seeds its envs with ``seed, seed + 1, …`` (Gymnasium's vector-env convention), so
    episode ``i`` of a batched evaluation is the episode a single env seeded ``seed + i`` plays.
    ``evaluation`` builds the env greedy evaluations score (the Atari preset's rewards unclipped).
    """
    base = _base_env(cfg, num_envs, evaluation=evaluation)
    key = observation_key(cfg, base)
    spec = base.observation_spec_unbatched[key]
    is_image = spec.dtype == torch.uint8 and len(spec.shape) == 3 and spec.shape[-1] in (1, 3, 4)
    image_only = {f"blur_sigma={cfg.blur_sigma} blurs": cfg.blur_sigma is not None,
                  "median_color_distance=true maps": cfg.median_color_distance}
    for setting, is_set in image_only.items():
        if is_set and not is_image:
            raise ConfigError(f"{setting} images, but {cfg.env!r}'s observation {key!r} is "
                              f"{spec.dtype} of shape {tuple(spec.shape)}, not a uint8 (H, W, C) image")
    transforms = image_transforms(cfg, key, tuple(spec.shape)) if is_image else []
    if cfg.frame_stack > 1:
        transforms.append(CatFrames(N=cfg.frame_stack, dim=-3 if is_image else -1, in_keys=[key]))
    action_spec = base.action_spec_unbatched
    if not isinstance(action_spec, (OneHot, Categorical)):
        if cfg.discretize is None:
            raise ConfigError(
                f"{cfg.env!r} has a continuous action space ({type(action_spec).__name__}); "
                "set discretize=N bins per dimension"
            )
        joint_action_count(cfg.discretize, tuple(action_spec.shape))
        transforms.append(ProductActionDiscretizer(num_intervals=cfg.discretize))
    transforms += [StepCounter(), RewardSum()]
    env = base if isinstance(base, TransformedEnv) else TransformedEnv(base)  # no nested TransformedEnv
    env.append_transform(Compose(*transforms))
    env.set_seed(seed)
    return env


def byte_image_keys(env: EnvBase) -> list[NestedKey]:
    """The keys of a transition whose images ``ToTensorImage`` made from bytes: each key and its ``("next", key)``.

    Their values lie in ``[0, 1]`` (GrayScale, Resize and CatFrames after it keep them there), so a
    replay may store them as bytes (:func:`~torchrl_elm.replay_storage.pixels_as_bytes`).

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> byte_image_keys(make_env(load_config(env="torchrl_elm/Maze-v0"), seed=0))
        ['pixels', ('next', 'pixels')]
        >>> byte_image_keys(make_env(load_config(env="CartPole-v1"), seed=0))
        []
    """
    transforms = flat_transforms(env.transform) if isinstance(env, TransformedEnv) else []
    return [k for t in transforms if isinstance(t, ToTensorImage) for key in t.out_keys for k in (key, ("next", key))]


def flat_transforms(transform: Transform) -> list[Transform]:
    """``transform`` and the transforms of every ``Compose`` inside it, in the order they apply."""
    if isinstance(transform, Compose):
        return [t for inner in transform.transforms for t in flat_transforms(inner)]
    return [transform]


def make_eval_env(cfg: TrainConfig, seeds: list[int]) -> TransformedEnv:
    """The env an evaluation on ``seeds`` runs in: one env per episode, all stepped together.

    Envs observed through ``from_pixels`` renders play their episodes one after the other.
    """
    batched = not cfg.from_pixels and len(seeds) > 1
    return make_env(cfg, seed=seeds[0], num_envs=len(seeds) if batched else 1, evaluation=True)


def standardizes(cfg: TrainConfig) -> bool:
    """Whether the encoder's input is standardised: ``cfg.standardize``, or when unset the model's
    default — but not for CH-ELM with a pre-trained ``model_kwargs.trunk`` (a weights file or a DQN
    run), whose convs read pixels as they were trained on them: standardised, the digits trunk's
    sorting-by-shape run held out 7.2 where raw pixels gave 8.4 (recipes/README.md); nor with a
    keypoint trunk (``model_kwargs.keypoints``), which z-scores each image itself as KP-ELM does.

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> standardizes(load_config(model="helm")), standardizes(load_config(model="kpelm"))
        (True, False)
        >>> standardizes(load_config(model="kpelm", standardize=True))
        True
        >>> standardizes(load_config(model="chelm")), standardizes(load_config(model="chelm", model_kwargs={"trunk": "t.pt"}))
        (True, False)
        >>> standardizes(load_config(model="chelm", model_kwargs={"keypoints": {"num_maps": 16}}))
        False
    """
    if cfg.standardize is not None:
        return cfg.standardize
    if cfg.model == "chelm" and (cfg.model_kwargs.get("trunk") is not None or cfg.model_kwargs.get("keypoints") is not None):
        return False
    return MODELS[cfg.model].standardize


def make_encoder(cfg: TrainConfig, in_shape: tuple[int, ...], key: str) -> FeatureModule:
    """The configured feature module (``Standardized`` when :func:`standardizes`), ``key`` → ``hidden``."""
    trunk, standardize = cfg.model_kwargs.get("trunk"), standardizes(cfg)
    if standardize and cfg.model == "chelm" and isinstance(trunk, str) and Path(trunk).is_dir():
        raise ConfigError(f"model_kwargs.trunk={trunk!r} is a DQN run, whose convs read raw [0, 1] pixels: "
                          "set standardize: false (or leave it unset)")
    encoder = _make_model(cfg, in_shape, key)
    return Standardized(encoder) if standardize else encoder


def _make_model(cfg: TrainConfig, in_shape: tuple[int, ...], key: str) -> FeatureModule:
    spec = MODELS[cfg.model]
    if spec.image_only and len(in_shape) != 3:
        raise ConfigError(f"model {cfg.model!r} needs image observations (C, H, W), got shape {in_shape}")
    return _build_model(cfg, TypeError, in_shape=in_shape, seed=cfg.seed, in_key=key, out_key="hidden")


def _build_model(cfg: TrainConfig, rejections: type[Exception] | tuple[type[Exception], ...], **common):
    """``cfg.model``'s builder on ``common`` and its defaults overridden by ``model_kwargs``;
    ``rejections`` raised by the builder become a ConfigError naming the model."""
    spec = MODELS[cfg.model]
    try:
        return spec.build(**common, **{**spec.defaults, **cfg.model_kwargs})
    except rejections as err:
        raise ConfigError(f"bad model_kwargs for model {cfg.model!r}: {err}") from err


@dataclass
class ELMAgent:
    """The pieces of an ELM Q-learning agent.

    ``actor`` is the QValueActor the loss solves; ``greedy`` is what evaluation runs and
    ``policy`` (greedy + ε-greedy) what the collector runs.
    """

    encoder: FeatureModule
    head: LstsqHead
    actor: QValueActor
    exploration: EGreedyModule
    greedy: TensorDictSequential
    policy: TensorDictSequential
    loss: LstsqQLoss
    obs_key: str


@dataclass
class DQNAgent:
    """The pieces of the DQN baseline: the same actor, exploration and policies around a
    gradient-trained :class:`~torchrl_elm.modules.QNetwork` and TorchRL's ``DQNLoss``."""

    network: QNetwork
    actor: QValueActor
    exploration: EGreedyModule
    greedy: TensorDictSequential
    policy: TensorDictSequential
    loss: DQNLoss
    obs_key: str


def make_agent(cfg: TrainConfig, env: EnvBase) -> ELMAgent | DQNAgent:
    """Encoder → LstsqHead in a QValueActor, ε-greedy exploration and the closed-form loss
    (for ``model: dqn``, the QNetwork in a QValueActor and TorchRL's ``DQNLoss``)."""
    key = observation_key(cfg, env)
    in_shape = tuple(env.observation_spec_unbatched[key].shape)
    action_spec = env.action_spec_unbatched
    num_actions = action_spec.shape[-1] if isinstance(action_spec, OneHot) else action_spec.n
    spec = MODELS[cfg.model]
    if spec.gradient:
        return _make_dqn_agent(cfg, env, key, in_shape, action_spec, num_actions)
    encoder = make_encoder(cfg, in_shape, key)
    head = LstsqHead(
        in_features=encoder.out_features,
        out_features=num_actions,
        per_output=True,
        ridge=cfg.ridge,
        prior=cfg.prior,
    )
    actor = QValueActor(TensorDictSequential(encoder, head), spec=action_spec)
    loss = LstsqQLoss(
        actor,
        gamma=cfg.gamma,
        double_dqn=cfg.double_dqn,
        advantage_learning=cfg.advantage_learning,
        mode=cfg.loss_mode,
        bellman_iterations=cfg.bellman_iterations,
        bellman_tol=cfg.bellman_tol,
        decay=cfg.decay,
        all_reduce_stats=is_distributed(),  # data-parallel: every rank solves the β of all ranks' data
    )
    exploration, greedy, policy = _policies(cfg, actor, loss, action_spec)
    return ELMAgent(encoder, head, actor, exploration, greedy, policy, loss, key)


def _make_dqn_agent(cfg: TrainConfig, env: EnvBase, key: str, in_shape: tuple[int, ...],
                    action_spec: OneHot | Categorical, num_actions: int) -> DQNAgent:
    network = _build_model(cfg, (TypeError, ValueError), in_shape=in_shape, num_actions=num_actions, seed=cfg.seed)
    actor = QValueActor(network, in_keys=[key], spec=action_spec)
    loss = DQNLoss(actor, loss_function=cfg.td_loss, delay_value=True, double_dqn=cfg.double_dqn,
                   action_space=action_spec)
    loss.make_value_estimator(gamma=cfg.gamma)
    exploration, greedy, policy = _policies(cfg, actor, loss, action_spec)
    return DQNAgent(network, actor, exploration, greedy, policy, loss, key)


def _policies(cfg: TrainConfig, actor: QValueActor, loss: torch.nn.Module,
              action_spec: OneHot | Categorical) -> tuple[EGreedyModule, TensorDictSequential, TensorDictSequential]:
    """ε-greedy exploration, the greedy policy and the exploring policy, on ``cfg.device``."""
    exploration = EGreedyModule(
        spec=action_spec, eps_init=cfg.eps_start, eps_end=cfg.eps_end, annealing_num_steps=cfg.eps_frames
    )
    if cfg.preset == "atari":  # a lost life ends the bootstrap, not the episode (TorchRL's DQN Atari)
        loss.set_keys(terminated=END_OF_LIFE)
    device = torch.device(cfg.device)
    for module in (actor, exploration, loss):
        module.to(device)
    return exploration, TensorDictSequential(actor), TensorDictSequential(actor, exploration)
