"""TorchRL loggers for a run (CSV by default; TensorBoard and W&B, offline-capable, on request)."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torchrl.record.loggers import Logger, get_logger

from torchrl_elm.config import ConfigError, TrainConfig

_EXTRA = {"wandb": ("wandb", "wandb"), "tensorboard": ("tensorboard", "tensorboard")}


def make_logger(cfg: TrainConfig, out_dir: Path) -> Logger | None:
    """``get_logger`` for ``cfg.logger`` writing under ``out_dir``; None for ``"none"``.

    W&B honours ``WANDB_MODE`` (``offline`` needs no server) and logs the resolved config.
    """
    if cfg.logger == "none":
        return None
    if cfg.logger in _EXTRA:
        module, extra = _EXTRA[cfg.logger]
        if importlib.util.find_spec(module) is None:
            raise ConfigError(f"logger {cfg.logger!r} needs the {extra!r} extra: pip install 'torchrl_elm[{extra}]'")
    name = out_dir.name
    kwargs: dict[str, Any] = {}
    if cfg.logger == "wandb":
        kwargs["wandb_kwargs"] = {
            "mode": os.environ.get("WANDB_MODE", "offline"),
            "dir": str(out_dir),
            "config": cfg.to_dict(),
            "project": "torchrl_elm",
        }
    logger = get_logger(cfg.logger, logger_name=str(out_dir / "logs"), experiment_name=name, **kwargs)
    if cfg.logger != "wandb":
        logger.log_hparams(_flat(cfg.to_dict()))
    return logger


def _flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in d.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value if isinstance(value, (int, float, str, bool)) else str(value)
    return out


def log_metrics(logger: Logger | None, metrics: dict[str, float], step: int) -> None:
    """Logs each scalar under its (already prefixed) name."""
    if logger is None:
        return
    for name, value in metrics.items():
        if value is not None:
            logger.log_scalar(name, float(value), step=step)


def log_video(logger: Logger | None, name: str, frames: list[np.ndarray], step: int, fps: int = 8) -> None:
    """Sends an episode's frames ``(T, H, W, 3)`` uint8 to loggers that take video (W&B)."""
    if logger is None or not frames or type(logger).__name__ != "WandbLogger":
        return
    video = torch.from_numpy(np.stack(frames)).permute(0, 3, 1, 2)[None]  # (1, T, C, H, W)
    logger.log_video(name, video, step=step, fps=fps, format="gif")


def close_logger(logger: Logger | None) -> None:
    """Flushes and closes the backend where it needs it (W&B runs, TensorBoard writers)."""
    if logger is None:
        return
    experiment = getattr(logger, "experiment", None)
    if type(logger).__name__ == "WandbLogger" and experiment is not None:
        experiment.finish()
    elif hasattr(experiment, "close"):
        experiment.close()
