"""Builds the TorchRL pieces of a run from a TrainConfig: env + transforms, encoder, actor, loss."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium
import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torchrl.data import Categorical, MultiOneHot, OneHot, Unbounded
from torchrl.envs import (
    ActionDiscretizer,
    CatFrames,
    Compose,
    EnvBase,
    GrayScale,
    GymEnv,
    RewardSum,
    StepCounter,
    ToTensorImage,
    TransformedEnv,
)
from torchrl.envs.libs.gym import default_info_dict_reader
from torchrl.modules import EGreedyModule, QValueActor

from torchrl_elm.config import ConfigError, TrainConfig
from torchrl_elm.modules import (
    CHELMEncoder,
    ConvTrunk,
    FeatureModule,
    HELMEncoder,
    LRFEncoder,
    LstsqHead,
    RandomFeatures,
    Standardized,
)
from torchrl_elm.objectives import LstsqQLoss
from torchrl_elm.transforms import Resize

MODEL_DEFAULTS: dict[str, dict[str, Any]] = {
    "elm": {"num_features": 1024, "activation": "tanh"},
    "helm": {"hidden_sizes": (256, 256), "num_features": 1024},
    "lrf": {"num_maps": 8, "filter_size": 5, "pool_size": 3, "pool_stride": 4},
    "chelm": {
        "trunk_kwargs": {"channels": (16, 32), "kernel_sizes": (5, 3), "strides": (2, 2)},
        "helm": {"hidden_sizes": (256,), "num_features": 1024},
    },
}
"""Per-model encoder defaults; ``TrainConfig.model_kwargs`` overrides them key by key."""


def _import_project_envs(env_id: str) -> None:
    if env_id.startswith("torchrl_elm/") or env_id.startswith("envs:"):
        import envs  # noqa: F401  (registers the project's ids)


def env_reward_threshold(env_id: str) -> float | None:
    """The ``reward_threshold`` of a registered Gymnasium id, or None."""
    _import_project_envs(env_id)
    try:
        return gymnasium.spec(env_id.split(":", 1)[-1] if env_id.startswith("envs:") else env_id).reward_threshold
    except gymnasium.error.Error:
        return None


def _base_env(cfg: TrainConfig) -> GymEnv:
    _import_project_envs(cfg.env)
    try:
        env = GymEnv(cfg.env, from_pixels=cfg.from_pixels, pixels_only=False, **cfg.env_kwargs)
    except gymnasium.error.Error as err:
        raise ConfigError(f"unknown or unusable env id {cfg.env!r}: {err}") from err
    except TypeError as err:
        raise ConfigError(f"bad env_kwargs {cfg.env_kwargs!r} for {cfg.env!r}: {err}") from err
    if _reports_success(cfg):
        spec = {"is_success": Unbounded((), dtype=torch.bool)}
        env.set_info_dict_reader(default_info_dict_reader(["is_success"], spec=spec))
    return env


def _reports_success(cfg: TrainConfig) -> bool:
    """Whether the env's info dict carries ``is_success``, probed by one reset of a throwaway env."""
    _import_project_envs(cfg.env)
    probe = gymnasium.make(cfg.env, **cfg.env_kwargs)
    try:
        _, info = probe.reset(seed=0)
        return "is_success" in info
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


def make_env(cfg: TrainConfig, *, seed: int) -> TransformedEnv:
    """GymEnv + TorchRL transforms (images: ToTensorImage, GrayScale, Resize, CatFrames)."""
    base = _base_env(cfg)
    key = observation_key(cfg, base)
    spec = base.observation_spec[key]
    transforms = []
    is_image = spec.dtype == torch.uint8 and len(spec.shape) == 3 and spec.shape[-1] in (1, 3, 4)
    if is_image:
        transforms.append(ToTensorImage(in_keys=[key]))
        if cfg.grayscale:
            transforms.append(GrayScale(in_keys=[key]))
        if tuple(spec.shape[:2]) != (cfg.image_size, cfg.image_size):
            transforms.append(Resize(cfg.image_size, cfg.image_size, in_keys=[key]))
    if cfg.frame_stack > 1:
        transforms.append(CatFrames(N=cfg.frame_stack, dim=-3 if is_image else -1, in_keys=[key]))
    if not isinstance(base.action_spec, (OneHot, Categorical)):
        if cfg.discretize is None:
            raise ConfigError(
                f"{cfg.env!r} has a continuous action space ({type(base.action_spec).__name__}); "
                "set discretize=N bins per dimension"
            )
        if base.action_spec.shape[-1:] != (1,):
            raise ConfigError(
                f"discretize supports 1-dimensional continuous actions; {cfg.env!r} has action shape "
                f"{tuple(base.action_spec.shape)}"
            )
        transforms.append(ActionDiscretizer(num_intervals=cfg.discretize, categorical=False))
    transforms += [StepCounter(), RewardSum()]
    env = TransformedEnv(base, Compose(*transforms))
    env.set_seed(seed)
    return env


def make_encoder(cfg: TrainConfig, in_shape: tuple[int, ...], key: str) -> FeatureModule:
    """The configured feature module (``Standardized`` when ``cfg.standardize``), ``key`` → ``hidden``."""
    encoder = _make_model(cfg, in_shape, key)
    return Standardized(encoder) if cfg.standardize else encoder


def _make_model(cfg: TrainConfig, in_shape: tuple[int, ...], key: str) -> FeatureModule:
    kwargs = {**MODEL_DEFAULTS[cfg.model], **cfg.model_kwargs}
    common = {"in_shape": in_shape, "seed": cfg.seed, "in_key": key, "out_key": "hidden"}
    try:
        if cfg.model == "elm":
            return RandomFeatures(**common, **kwargs)
        if cfg.model == "helm":
            return HELMEncoder(**common, **kwargs)
        if len(in_shape) != 3:
            raise ConfigError(f"model {cfg.model!r} needs image observations (C, H, W), got shape {in_shape}")
        if cfg.model == "lrf":
            return LRFEncoder(**common, **kwargs)
        trunk = kwargs.pop("trunk", None)
        trunk_kwargs = kwargs.pop("trunk_kwargs")
        if trunk is None:  # no weights given: a seeded, frozen random conv trunk
            torch.manual_seed(cfg.seed)
            return CHELMEncoder(trunk=ConvTrunk(in_channels=in_shape[0], **trunk_kwargs), **common, **kwargs)
        # A weights file: its own saved architecture, unless the user spelled one out.
        return CHELMEncoder(trunk=trunk, trunk_kwargs=cfg.model_kwargs.get("trunk_kwargs"), **common, **kwargs)
    except TypeError as err:
        raise ConfigError(f"bad model_kwargs for model {cfg.model!r}: {err}") from err


def _discrete_action_spec(env: EnvBase) -> OneHot | Categorical:
    """The env's action spec as OneHot/Categorical (a 1-d discretized action is one one-hot)."""
    spec = env.action_spec
    if isinstance(spec, MultiOneHot) and len(spec.nvec) == 1:
        return OneHot(int(spec.nvec[0]), dtype=spec.dtype, device=spec.device)
    return spec


class _CastAction(torch.nn.Module):
    """Casts the one-hot action to the env's dtype (ActionDiscretizer indexes with a bool mask)."""

    def __init__(self, dtype: torch.dtype) -> None:
        super().__init__()
        self.dtype = dtype

    def forward(self, action: torch.Tensor) -> torch.Tensor:
        return action.to(self.dtype)


@dataclass
class Agent:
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


def make_agent(cfg: TrainConfig, env: EnvBase) -> Agent:
    """Encoder → LstsqHead in a QValueActor, ε-greedy exploration and the closed-form loss."""
    key = observation_key(cfg, env)
    in_shape = tuple(env.observation_spec[key].shape)
    encoder = make_encoder(cfg, in_shape, key)
    action_spec = _discrete_action_spec(env)
    head = LstsqHead(
        in_features=encoder.out_features,
        out_features=action_spec.shape[-1] if isinstance(action_spec, OneHot) else action_spec.n,
        per_output=True,
        ridge=cfg.ridge,
        prior=cfg.prior,
    )
    actor = QValueActor(TensorDictSequential(encoder, head), spec=action_spec)
    exploration = EGreedyModule(
        spec=action_spec, eps_init=cfg.eps_start, eps_end=cfg.eps_end, annealing_num_steps=cfg.eps_frames
    )
    loss = LstsqQLoss(
        actor,
        gamma=cfg.gamma,
        double_dqn=cfg.double_dqn,
        mode=cfg.loss_mode,
        bellman_iterations=cfg.bellman_iterations,
        decay=cfg.decay,
    )
    device = torch.device(cfg.device)
    for module in (actor, exploration, loss):
        module.to(device)
    cast = []
    if isinstance(env.action_spec, MultiOneHot):  # QValueModule emits int64 one-hots
        cast = [TensorDictModule(_CastAction(env.action_spec.dtype), in_keys=["action"], out_keys=["action"])]
    greedy = TensorDictSequential(actor, *cast)
    policy = TensorDictSequential(actor, exploration, *cast)
    return Agent(encoder, head, actor, exploration, greedy, policy, loss, key)
