"""TorchRL loggers for a run (CSV by default; TensorBoard and W&B, offline-capable, on request).

Where each backend writes, for a run folder ``<out>``:

* ``csv``: ``<out>/logs/<out.name>/scalars/<prefix>/<metric>.csv`` (``step,value`` rows).
* ``tensorboard``: ``<out>/logs/<out.name>/events.out.tfevents.*`` (the hparams in a subfolder).
* ``wandb``: ``<out>/wandb/offline-run-<date>_<time>-<id>/`` when ``WANDB_MODE`` is ``offline`` (the
  default): ``run-<id>.wandb`` holds everything (config, metrics, summary); ``files/media/videos/``
  the greedy-episode GIF. Offline, W&B writes no ``config.yaml`` / ``wandb-summary.json``: the
  server builds them at ``wandb sync <out>/wandb/offline-run-*`` (or ``wandb sync --yes`` run in
  ``<out>``, which uploads every unsynced run of ``<out>/wandb``).
* ``none``: nothing.

A run folder holds one run: like ``summary.json`` and ``checkpoint.pt``, the CSV / TensorBoard
logs of an earlier run into the same folder are replaced (TorchRL's CSV logger would append to
them, mixing both runs' curves). W&B runs are separate folders and are kept.
"""

from __future__ import annotations

import importlib.util
import io
import logging
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from torchrl.record.loggers import Logger, get_logger

from torchrl_elm.config import ConfigError, TrainConfig

log = logging.getLogger(__name__)

_EXTRA = {"wandb": ("wandb", "wandb"), "tensorboard": ("tensorboard", "tensorboard")}


def make_logger(cfg: TrainConfig, out_dir: Path) -> Logger | None:
    """``get_logger`` for ``cfg.logger`` writing under ``out_dir``; None for ``"none"``.

    W&B honours ``WANDB_MODE`` (default ``offline``, which needs no server or account), writes its
    run folder under ``out_dir/wandb`` and logs the resolved config as the run's config. CSV and
    TensorBoard write under ``out_dir/logs/<out_dir.name>`` and get the flattened config as hparams.

    Args:
        cfg: the run's configuration (``cfg.logger`` picks the backend).
        out_dir: the run folder.

    Returns:
        The TorchRL logger, or None when ``cfg.logger == "none"``.

    Raises:
        ConfigError: when the backend's optional package is not installed, naming the extra.

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> make_logger(load_config(logger="none"), Path("/tmp/run")) is None
        True
    """
    if cfg.logger == "none":
        return None
    if cfg.logger in _EXTRA:
        module, extra = _EXTRA[cfg.logger]
        if importlib.util.find_spec(module) is None:
            raise ConfigError(
                f"logger {cfg.logger!r} needs the {extra!r} extra: pip install 'torchrl_elm[{extra}]'"
            )
    name = out_dir.name
    if cfg.logger == "wandb":
        wandb_kwargs: dict[str, Any] = {
            "mode": os.environ.get("WANDB_MODE", "offline"),
            "config": cfg.to_dict(),
            "project": os.environ.get("WANDB_PROJECT", "torchrl_elm"),
            # TorchRL would otherwise overwrite config["env"] (the env id) with the package list
            "log_env_packages": False,
        }
        # the logger's directory is W&B's ``dir``: the run lands in ``out_dir/wandb/``
        return get_logger("wandb", logger_name=str(out_dir), experiment_name=name, wandb_kwargs=wandb_kwargs)
    previous = out_dir / "logs" / name
    if previous.is_dir():
        log.warning("replacing the logs of an earlier run in %s", previous)
        shutil.rmtree(previous)
    logger = get_logger(cfg.logger, logger_name=str(out_dir / "logs"), experiment_name=name)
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


def _is_wandb(logger: Logger) -> bool:
    return type(logger).__name__ == "WandbLogger"


def log_metrics(logger: Logger | None, metrics: dict[str, float | None], step: int) -> None:
    """Logs the scalars under their (already prefixed) names at ``step``; None values are skipped.

    One ``Logger.log_metrics`` call: W&B gets a single history row per call (with TorchRL's
    per-prefix ``train/step``, ``eval/step`` … step metrics), CSV and TensorBoard one point per name.

    Args:
        logger: a logger from :func:`make_logger` (None does nothing).
        metrics: ``{"eval/return_mean": 0.5, ...}``.
        step: the environment frame count.
    """
    scalars = {name: float(value) for name, value in metrics.items() if value is not None}
    if logger is None or not scalars:
        return
    logger.log_metrics(scalars, step=step)


def log_video(logger: Logger | None, name: str, frames: list[np.ndarray], step: int, fps: int = 8) -> None:
    """Sends an episode's ``(H, W, 3)`` uint8 frames as a GIF to loggers that take video (W&B).

    The GIF is encoded by :func:`torchrl_elm.video.write_video` (imageio + Pillow) and handed to
    ``wandb.Video`` as bytes, so neither moviepy (which ``wandb.Video`` needs for raw arrays and
    TorchRL's ``WandbLogger.log_video`` insists on) nor ffmpeg is needed. Other backends, and a
    missing imageio, skip the video with a log message: a finished training run never fails on it.

    Args:
        logger: a logger from :func:`make_logger` (None does nothing).
        name: the media key, e.g. ``"eval/video"``.
        frames: the episode's frames.
        step: the environment frame count.
        fps: frames per second of the GIF.
    """
    if logger is None or not frames or not _is_wandb(logger):
        return
    import wandb

    from torchrl_elm.video import write_video

    with tempfile.TemporaryDirectory() as tmp:
        try:
            path = write_video(Path(tmp) / "episode.gif", frames, fps=fps)
        except ImportError as err:
            log.warning("video %r not logged: %s", name, err)
            return
        gif = io.BytesIO(path.read_bytes())
    logger.log_metrics({name: wandb.Video(gif, format="gif")}, step=step)


def close_logger(logger: Logger | None) -> None:
    """Flushes and closes the backend: finishes a W&B run, closes TensorBoard writers and CSV files.

    When it returns, the files on disk are complete (an offline W&B run can be ``wandb sync``-ed),
    and a new :func:`make_logger` in the same process starts a fresh W&B run.

    Args:
        logger: a logger from :func:`make_logger` (None does nothing).
    """
    if logger is None:
        return
    experiment = getattr(logger, "experiment", None)
    if experiment is None:
        return
    if _is_wandb(logger):
        import wandb

        experiment.finish()
        if wandb.run is None:
            # finish() can return before wandb-core has flushed the run's ``.wandb`` file (seen
            # offline with wandb 0.31, ~1 run in 3); shutting the service down waits for it. The
            # next ``wandb.init`` starts a fresh service. Skipped while another run is active.
            wandb.teardown()
    elif hasattr(experiment, "close"):  # TensorBoard's SummaryWriter
        experiment.close()
    else:  # TorchRL's CSVExperiment keeps one open file per metric until garbage collection
        for file in getattr(experiment, "files", {}).values():
            file.close()
        getattr(experiment, "files", {}).clear()
