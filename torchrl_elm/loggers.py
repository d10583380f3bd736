"""TorchRL loggers for a run (CSV by default; TensorBoard and W&B, offline-capable, on request).

Where each backend writes, for a run folder ``<out>``:

* ``csv``: ``<out>/logs/<out.name>/scalars/<prefix>/<metric>.csv`` (``step,value`` rows).
* ``tensorboard``: ``<out>/logs/<out.name>/events.out.tfevents.*``: the scalars, the greedy-episode
  GIF (an animated image summary, as ``SummaryWriter.add_video`` writes it, but encoded without
  moviepy) and, at the end, the hparams with the run's final metrics, all in the one run
  (``add_hparams`` would write a separate run).
* ``wandb``: online to the W&B server when you are logged in (``wandb login``, ``WANDB_API_KEY``
  or a netrc entry) and ``WANDB_MODE`` is unset; otherwise (or with ``WANDB_MODE=offline``)
  ``<out>/wandb/offline-run-<date>_<time>-<id>/``: ``run-<id>.wandb`` holds everything (config, metrics, summary); ``files/media/videos/``
  the greedy-episode GIF. Offline, W&B writes no ``config.yaml`` / ``wandb-summary.json``: the
  server builds them at ``wandb sync <out>/wandb/offline-run-*`` (or ``wandb sync --yes`` run in
  ``<out>``, which uploads every unsynced run of ``<out>/wandb``).
* ``none``: nothing.

A run writes its logs into its fresh staging folder (:mod:`torchrl_elm.run_folder`), so they never
mix with an earlier run's. A resumed run continues its CSV files from its checkpoint's step (rows
logged after it are dropped) and tells TensorBoard to purge the events after it; W&B starts a
new offline run beside the first. Media logging never fails a run: a video that cannot be
encoded or logged is skipped with a warning.
"""

from __future__ import annotations

import importlib.util
import io
import logging
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from torchrl.record.loggers import Logger, get_logger

from torchrl_elm.atomic_files import write_text_atomic
from torchrl_elm.config import ConfigError, TrainConfig

log = logging.getLogger(__name__)

_EXTRA = {"wandb": ("wandb", "wandb"), "tensorboard": ("tensorboard", "tensorboard")}


def check_logger(cfg: TrainConfig) -> None:
    """Raises ConfigError, naming the extra to install, when ``cfg.logger``'s package is missing.

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> check_logger(load_config(logger="csv"))
    """
    if cfg.logger in _EXTRA:
        module, extra = _EXTRA[cfg.logger]
        if importlib.util.find_spec(module) is None:
            raise ConfigError(
                f"logger {cfg.logger!r} needs the {extra!r} extra: pip install 'torchrl_elm[{extra}]'"
            )


def make_logger(cfg: TrainConfig, out_dir: Path, *, name: str | None = None,
                resume_step: int | None = None) -> Logger | None:
    """``get_logger`` for ``cfg.logger`` writing under ``out_dir``; None for ``"none"``.

    W&B runs in ``WANDB_MODE`` when it is set, else online when W&B finds your login and offline
    (no server or account needed) when it does not (:func:`wandb_mode`); it writes its run folder
    under ``out_dir/wandb``, logs the resolved config as the run's config and takes the project,
    entity, group and tags from ``cfg.wandb_*`` / ``cfg.tags``. CSV and TensorBoard write under
    ``out_dir/logs/<name>``; CSV gets the flattened config as hparams now, TensorBoard with the
    final metrics (:func:`log_final_metrics`).

    Args:
        cfg: the run's configuration (``cfg.logger`` picks the backend).
        out_dir: the folder the run writes into.
        name: the experiment name (default: ``out_dir.name``).
        resume_step: for a resumed run, the step of its checkpoint: the CSV rows after it are
            dropped (0 drops them all), TensorBoard purges the events after it, the hparams are
            not logged again.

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
    check_logger(cfg)
    name = name or out_dir.name
    if cfg.logger == "wandb":
        wandb_kwargs: dict[str, Any] = {
            "mode": wandb_mode(),
            "config": cfg.to_dict(),
            "project": cfg.wandb_project or os.environ.get("WANDB_PROJECT", "torchrl_elm"),
            "entity": cfg.wandb_entity,
            "group": cfg.wandb_group,
            "tags": list(cfg.tags) or None,
            # TorchRL would otherwise overwrite config["env"] (the env id) with the package list
            "log_env_packages": False,
        }
        # the logger's directory is W&B's ``dir``: the run lands in ``out_dir/wandb/``
        return get_logger("wandb", logger_name=str(out_dir), experiment_name=name, wandb_kwargs=wandb_kwargs)
    if resume_step is not None and cfg.logger == "csv":
        trim_csv_logs(out_dir / "logs" / name, resume_step)
    logger = get_logger(cfg.logger, logger_name=str(out_dir / "logs"), experiment_name=name)
    if resume_step is None:
        if cfg.logger == "csv":  # TensorBoard gets them with the final metrics
            logger.log_hparams(_flat(cfg.to_dict()))
    elif cfg.logger == "tensorboard":
        from torch.utils.tensorboard import SummaryWriter

        log_dir = logger.experiment.log_dir
        logger.experiment.close()
        logger.experiment = SummaryWriter(log_dir=log_dir, purge_step=resume_step + 1)
    return logger


def wandb_mode() -> str:
    """``WANDB_MODE`` when set; else ``online`` when W&B finds a login (key or netrc), ``offline`` if not.

    The login is looked up with ``wandb.login(prompt=False, verify=False)``: no prompt, no network.

    Examples:
        >>> saved = os.environ.get("WANDB_MODE")
        >>> os.environ["WANDB_MODE"] = "offline"
        >>> wandb_mode()
        'offline'
        >>> _ = os.environ.pop("WANDB_MODE") if saved is None else os.environ.update(WANDB_MODE=saved)
    """
    mode = os.environ.get("WANDB_MODE")
    if mode:
        return mode
    import wandb

    try:
        logged_in = wandb.login(prompt=False, verify=False)
    except Exception as err:  # a broken settings file or netrc: W&B could not log in either
        log.warning("W&B login not usable (%s: %s); logging offline", type(err).__name__, err)
        logged_in = False
    return "online" if logged_in else "offline"


def trim_csv_logs(log_dir: Path, step: int) -> None:
    """Drops the rows after ``step`` (and any half-written last row) from a CSV log folder.

    Each file is rewritten atomically, so a crash while trimming loses nothing.

    Examples:
        >>> import tempfile
        >>> folder = Path(tempfile.mkdtemp())
        >>> _ = (folder / "scalars").mkdir(), (folder / "scalars" / "x.csv").write_text("40,1.0\\n80,2.0\\n12")
        >>> trim_csv_logs(folder, 40)
        >>> (folder / "scalars" / "x.csv").read_text()
        '40,1.0\\n'
    """
    for file in sorted((log_dir / "scalars").rglob("*.csv")):
        kept = []
        for line in file.read_text().splitlines(keepends=True):
            head = line.split(",", 1)[0]
            if line.endswith("\n") and head.lstrip("-").isdigit() and int(head) <= step:
                kept.append(line)
        write_text_atomic(file, "".join(kept))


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


def _is_tensorboard(logger: Logger) -> bool:
    return type(logger).__name__ == "TensorboardLogger"


def takes_video(logger: Logger | None) -> bool:
    """Whether :func:`log_video` sends videos to ``logger`` (W&B, TensorBoard), so frames are worth recording."""
    return logger is not None and (_is_wandb(logger) or _is_tensorboard(logger))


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


def log_final_metrics(logger: Logger | None, cfg: TrainConfig, metrics: dict[str, float | None], step: int) -> None:
    """Logs the run's final metrics at ``step``; TensorBoard also gets the hparams, with them, in the run.

    ``SummaryWriter.add_hparams`` writes the hparams into a new run (a subfolder) with copies of
    the metrics; here the three HParams summaries go to the run's own writer, so TensorBoard's
    HParams tab shows the config next to the run's own ``eval/final_*`` scalars.

    Args:
        logger: a logger from :func:`make_logger` (None does nothing).
        cfg: the run's configuration (its flattened fields are the hparams).
        metrics: ``{"eval/final_return_mean": 0.5, ...}``; None values are skipped.
        step: the environment frame count.
    """
    log_metrics(logger, metrics, step)
    if logger is None or not _is_tensorboard(logger):
        return
    from torch.utils.tensorboard.summary import hparams

    scalars = {name: float(value) for name, value in metrics.items() if value is not None}
    writer = logger.experiment._get_file_writer()
    for summary in hparams(_flat(cfg.to_dict()), scalars):
        writer.add_summary(summary)
    logger.experiment.flush()


def _tensorboard_gif(logger: Logger, name: str, gif: bytes, step: int) -> None:
    """An animated GIF as an image summary (what ``add_video`` writes once moviepy encoded it)."""
    from PIL import Image
    from tensorboard.compat.proto.summary_pb2 import Summary

    width, height = Image.open(io.BytesIO(gif)).size
    image = Summary.Image(height=height, width=width, colorspace=3, encoded_image_string=gif)
    logger.experiment._get_file_writer().add_summary(Summary(value=[Summary.Value(tag=name, image=image)]), step)


def log_video(logger: Logger | None, name: str, frames: list[np.ndarray], step: int, fps: int = 8) -> None:
    """Sends an episode's ``(H, W, 3)`` uint8 frames as a GIF to loggers that take video (W&B, TensorBoard).

    The GIF is encoded by :func:`torchrl_elm.video.write_video` (imageio + Pillow), then handed to
    ``wandb.Video`` as bytes, or written to TensorBoard as an animated image summary, so neither
    moviepy (which ``wandb.Video`` needs for raw arrays and TorchRL's ``log_video`` of both
    backends insists on) nor ffmpeg is needed. CSV skips the video; a missing imageio or any
    failure to encode or log it skips it with a warning: a training run never fails on it.

    Args:
        logger: a logger from :func:`make_logger` (None does nothing).
        name: the media key, e.g. ``"eval/video"``.
        frames: the episode's frames.
        step: the environment frame count.
        fps: frames per second of the GIF.
    """
    if not frames or not takes_video(logger):
        return
    from torchrl_elm.video import write_video

    try:
        with tempfile.TemporaryDirectory() as tmp:
            gif = write_video(Path(tmp) / "episode.gif", frames, fps=fps).read_bytes()
        if _is_wandb(logger):
            import wandb

            logger.log_metrics({name: wandb.Video(io.BytesIO(gif), format="gif")}, step=step)
        else:
            _tensorboard_gif(logger, name, gif, step)
    except Exception as err:  # a video never fails a run
        log.warning("video %r not logged: %s", name, err)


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
