"""Tiny training runs with every logger backend, checked on disk.

W&B runs offline (``WANDB_MODE=offline``, no network, no account). What wandb 0.31 writes offline,
under ``dir`` (= the run folder ``<out>``)::

    <out>/wandb/offline-run-<YYYYmmdd_HHMMSS>-<id>/
        run-<id>.wandb              every record of the run (config, history, summary, exit)
        files/media/videos/eval/video_<step>_<sha>.gif    logged media
        files/output.log, files/requirements.txt, logs/debug*.log

Offline, wandb 0.31 does *not* write ``files/config.yaml`` or ``files/wandb-summary.json`` (the
server builds those at ``wandb sync``), and ``wandb.sdk.internal.datastore`` is gone (the writer is
the Go ``wandb-core``). So :func:`_wandb_records` reads ``run-<id>.wandb`` directly: a 7-byte
``:W&B`` header, then LevelDB-log framed chunks (32 KiB blocks; 7-byte chunk header: CRC32,
little-endian length, type FULL=1/FIRST=2/MIDDLE=3/LAST=4) whose payloads are
``wandb.proto.wandb_internal_pb2.Record`` protobufs. The config is in the ``run`` record (plus
any later ``config`` records), the metrics in ``history`` records.
"""

from __future__ import annotations

import csv
import doctest
import importlib.util
import json
import logging
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from torchrl_elm import loggers
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.train import train

TINY = ["frames=120", "frames_per_batch=40", "init_random_frames=40", "encoder_fit_frames=40",
        "eval_interval=80", "eval_episodes=2", "bellman_iterations=2", "progress=false",
        "env_kwargs.size=5", "image_size=16", "model_kwargs.num_features=32"]
ENV = "torchrl_elm/Maze-v0"
SCALARS = ["train/loss_td", "train/td_error_rmse", "train/q_mean", "train/target_mean", "train/epsilon",
           "time/update_seconds", "time/train_seconds", "time/fps",
           "eval/return_mean", "eval/return_std", "eval/episode_length", "eval/success_rate", "eval/seconds"]
TRAIN_STEPS = [40, 80, 120]  # the warm-up's solve at 40 frames, then one per collector batch
EVAL_STEPS = {80, 120}  # eval_interval=80 and the last batch (none is due after the warm-up)
FINAL = ["eval/final_return_mean", "eval/final_return_std", "eval/final_episode_length", "eval/final_success_rate"]
"""The held-out final evaluation, logged once at the last step; the summary reports it."""


def _cfg(tmp_path: Path, logger: str, name: str = "run"):
    return load_config(env=ENV, model="elm", out=str(tmp_path / name), logger=logger, overrides=TINY)


@pytest.fixture
def offline_wandb(tmp_path, monkeypatch) -> Path:
    """W&B offline and silent, with every directory it might touch inside ``tmp_path``."""
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    for var, sub in [("WANDB_DIR", "wandb_dir"), ("WANDB_CACHE_DIR", "wandb_cache"),
                     ("WANDB_CONFIG_DIR", "wandb_config"), ("WANDB_DATA_DIR", "wandb_data"),
                     ("WANDB_ARTIFACT_DIR", "wandb_artifacts")]:
        monkeypatch.setenv(var, str(tmp_path / sub))
    monkeypatch.chdir(tmp_path)  # a stray relative ./wandb would land here, and is asserted absent
    return tmp_path


def _wandb_records(path: Path) -> Iterator[Any]:
    """Yields the protobuf records of an offline ``run-<id>.wandb`` file (format: module docstring)."""
    from wandb.proto import wandb_internal_pb2

    data = path.read_bytes()
    assert data[:4] == b":W&B", f"not a W&B transaction log: {data[:7]!r}"
    block, pos, chunks = 32768, 7, []
    while pos + 7 <= len(data):
        room = block - pos % block
        if room < 7:  # a block's tail too short for a chunk header is zero padding
            pos += room
            continue
        length, kind = int.from_bytes(data[pos + 4:pos + 6], "little"), data[pos + 6]
        chunks.append(data[pos + 7:pos + 7 + length])
        pos += 7 + length
        if kind in (1, 4):  # FULL or LAST: a whole record
            record = wandb_internal_pb2.Record()
            record.ParseFromString(b"".join(chunks))
            chunks = []
            yield record


def _read_wandb_run(run_dir: Path) -> tuple[dict[str, Any], list[dict[str, Any]], set[str]]:
    """The run's config, history rows (nested keys as nested dicts) and record types."""
    (log_file,) = run_dir.glob("run-*.wandb")
    config: dict[str, Any] = {}
    history: list[dict[str, Any]] = []
    kinds: set[str] = set()
    for record in _wandb_records(log_file):
        kind = record.WhichOneof("record_type")
        kinds.add(kind)
        if kind in ("run", "config"):
            items = record.run.config.update if kind == "run" else record.config.update
            config.update({item.key: json.loads(item.value_json) for item in items})
        elif kind == "history":
            row: dict[str, Any] = {}
            for item in record.history.item:
                *parents, leaf = list(item.nested_key) or [item.key]
                node = row
                for parent in parents:
                    node = node.setdefault(parent, {})
                node[leaf] = json.loads(item.value_json)
            history.append(row)
    return config, history, kinds


def _offline_runs(out: Path) -> list[Path]:
    return sorted(out.glob("wandb/offline-run-*"))


def test_wandb_offline_run_has_config_metrics_and_the_greedy_video(offline_wandb):
    """W&B: one offline run under ``<out>/wandb`` with the resolved config, the metrics and a GIF."""
    import imageio.v3 as iio
    import wandb

    summary = train(_cfg(offline_wandb, "wandb"))
    out = Path(summary["out"])
    (run_dir,) = _offline_runs(out)
    run_id = run_dir.name.rsplit("-", 1)[-1]
    assert (run_dir / f"run-{run_id}.wandb").stat().st_size > 0
    assert wandb.run is None, "close_logger must finish the run"
    assert not (out / "logs").exists(), "W&B needs no TorchRL log folder"
    assert not (offline_wandb / "wandb").exists() and not (offline_wandb / "wandb_dir").exists()

    config, history, kinds = _read_wandb_run(run_dir)
    assert "exit" in kinds, "the run was not finished (no exit record)"
    assert config["model"] == "elm" and config["env"] == ENV
    assert config["env_kwargs"] == {"size": 5} and config["frames"] == 120 and config["logger"] == "wandb"

    train_rows = [row for row in history if "train/td_error_rmse" in row]
    assert [row["train/step"] for row in train_rows] == TRAIN_STEPS
    assert all(set(SCALARS[:5]) <= set(row) and row["time/step"] == row["train/step"] for row in train_rows)
    eval_rows = [row for row in history if "eval/return_mean" in row]
    eval_steps = [row["eval/step"] for row in eval_rows]
    assert eval_steps == sorted(eval_steps) and set(eval_steps) == EVAL_STEPS
    (final_row,) = [row for row in history if FINAL[0] in row]
    assert set(FINAL) <= set(final_row) and final_row["eval/step"] == 120
    assert final_row["eval/final_return_mean"] == pytest.approx(summary["eval_return_mean"])
    assert final_row["eval/final_success_rate"] == pytest.approx(summary["eval_success_rate"])

    (video_row,) = [row for row in history if "eval/video" in row]
    video = video_row["eval/video"]
    assert video["_type"] == "video-file" and video["path"].startswith("media/videos/eval/")
    assert video_row["eval/step"] == 120
    gif = run_dir / "files" / video["path"]
    assert gif.suffix == ".gif" and gif.stat().st_size == video["size"]
    frames = iio.imread(gif, index=None)
    assert frames.ndim == 4 and frames.shape[0] >= 2 and frames.shape[-1] in (3, 4)


def test_wandb_runs_one_after_another_in_one_process(offline_wandb, monkeypatch, caplog):
    """``close_logger`` finishes the run: a second ``make_logger`` starts a new, separate run."""
    import wandb

    import torchrl_elm.video

    frames = [np.full((8, 8, 3), 40 * t, dtype=np.uint8) for t in range(4)]
    cfgs = [_cfg(offline_wandb, "wandb", name) for name in ("first", "second")]

    def no_imageio(*args, **kwargs):
        raise ImportError("writing videos needs imageio: pip install 'torchrl_elm[plots]'")

    with monkeypatch.context() as patch:  # first run: imageio missing, the video is skipped, not fatal
        patch.setattr(torchrl_elm.video, "write_video", no_imageio)
        logger = loggers.make_logger(cfgs[0], cfgs[0].output_dir())
        loggers.log_metrics(logger, {"eval/return_mean": 1.0, "eval/return_std": None}, step=5)
        with caplog.at_level(logging.WARNING, logger="torchrl_elm.loggers"):
            loggers.log_video(logger, "eval/video", frames, step=5)
        loggers.close_logger(logger)
    assert "video 'eval/video' not logged" in caplog.text and "torchrl_elm[plots]" in caplog.text
    assert wandb.run is None

    logger = loggers.make_logger(cfgs[1], cfgs[1].output_dir())
    loggers.log_metrics(logger, {"eval/return_mean": 2.0}, step=7)
    loggers.log_video(logger, "eval/video", frames, step=7)
    loggers.close_logger(logger)

    (first,), (second,) = (_offline_runs(cfg.output_dir()) for cfg in cfgs)
    assert first.name.rsplit("-", 1)[-1] != second.name.rsplit("-", 1)[-1]
    for run_dir, value, has_video in [(first, 1.0, False), (second, 2.0, True)]:
        _, history, kinds = _read_wandb_run(run_dir)
        assert "exit" in kinds
        assert [row["eval/return_mean"] for row in history if "eval/return_mean" in row] == [value]
        assert all("eval/return_std" not in row for row in history), "None values are not logged"
        assert any("eval/video" in row for row in history) is has_video
        assert bool(list(run_dir.glob("files/media/videos/eval/*.gif"))) is has_video


def test_tensorboard_event_files_hold_the_eval_scalars_hparams_and_video(tmp_path):
    """TensorBoard: one run under ``<out>/logs/<name>``, readable by ``EventAccumulator``."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    summary = train(_cfg(tmp_path, "tensorboard"))
    log_dir = Path(summary["out"]) / "logs" / "run"
    assert list(log_dir.glob("events.out.tfevents.*"))
    events = EventAccumulator(str(log_dir), size_guidance={"scalars": 0, "images": 0})
    events.Reload()
    assert set(SCALARS + FINAL) <= set(events.Tags()["scalars"])
    returns = events.Scalars("eval/return_mean")
    steps = [event.step for event in returns]
    assert steps == sorted(steps) and set(steps) == EVAL_STEPS
    (final,) = events.Scalars("eval/final_return_mean")
    assert final.step == 120 and final.value == pytest.approx(summary["eval_return_mean"])
    assert [event.step for event in events.Scalars("train/td_error_rmse")] == TRAIN_STEPS


    # the hparams sit in the run itself, next to its final metrics (no add_hparams subfolder run)
    from tensorboard.plugins.hparams import plugin_data_pb2

    assert [p for p in log_dir.iterdir() if p.is_dir()] == []
    content = events.PluginTagToContent("hparams")
    assert set(content) == {"_hparams_/experiment", "_hparams_/session_start_info", "_hparams_/session_end_info"}
    experiment = plugin_data_pb2.HParamsPluginData.FromString(content["_hparams_/experiment"]).experiment
    assert {info.name.tag for info in experiment.metric_infos} == set(FINAL)
    start = plugin_data_pb2.HParamsPluginData.FromString(content["_hparams_/session_start_info"]).session_start_info
    assert start.hparams["env"].string_value == ENV and start.hparams["frames"].number_value == 120
    assert start.hparams["env_kwargs.size"].number_value == 5

    # the greedy episode as an animated GIF image summary, written without moviepy
    (video,) = events.Images("eval/video")
    assert video.step == 120 and video.encoded_image_string[:6] == b"GIF89a"
    assert video.width >= 128 and video.height >= 128


def test_csv_is_the_default_with_one_file_per_scalar(tmp_path):
    """CSV (the default): ``<out>/logs/<name>/scalars/<prefix>/<metric>.csv`` with ``step,value`` rows."""
    cfg = load_config(env=ENV, model="elm", out=str(tmp_path / "run"), overrides=TINY)
    assert cfg.logger == "csv"
    summary = train(cfg)
    scalars = Path(summary["out"]) / "logs" / "run" / "scalars"

    def rows(name: str) -> list[tuple[int, float]]:
        with (scalars / f"{name}.csv").open() as f:
            return [(int(step), float(value)) for step, value in csv.reader(f)]

    for name in SCALARS:
        assert rows(name), f"{name}.csv is empty"
    evals = rows("eval/return_mean")
    steps = [step for step, _ in evals]
    assert steps == sorted(steps) and set(steps) == EVAL_STEPS
    assert rows("eval/final_return_mean") == [(120, pytest.approx(summary["eval_return_mean"]))]
    assert all(len(rows(name)) == 1 for name in FINAL)
    assert [step for step, _ in rows("train/td_error_rmse")] == TRAIN_STEPS
    assert [len(rows(name)) for name in SCALARS[-4:]] == [len(evals)] * 4
    hparams = (scalars.parent / "texts" / "hparams0.txt").read_text()
    assert f"env: {ENV}" in hparams and "model: elm" in hparams


def test_none_writes_no_logs(tmp_path):
    """``logger=none``: the run folder has the run's own files but no ``logs/`` or ``wandb/``."""
    summary = train(_cfg(tmp_path, "none"))
    out = Path(summary["out"])
    assert (out / "summary.json").exists()
    assert not (out / "logs").exists() and not (out / "wandb").exists()
    assert loggers.make_logger(_cfg(tmp_path, "none"), out) is None
    loggers.log_metrics(None, {"eval/return_mean": 1.0}, step=1)
    loggers.log_video(None, "eval/video", [np.zeros((4, 4, 3), np.uint8)], step=1)
    loggers.close_logger(None)


@pytest.mark.parametrize("backend", ["wandb", "tensorboard"])
def test_a_missing_optional_package_names_the_extra(backend, tmp_path, monkeypatch):
    """Without the backend's package ``make_logger`` raises a ConfigError naming the pip extra."""
    real_find_spec = importlib.util.find_spec
    monkeypatch.setattr(loggers.importlib.util, "find_spec",
                        lambda name, *args: None if name == backend else real_find_spec(name, *args))
    cfg = _cfg(tmp_path, backend)
    message = f"logger '{backend}' needs the '{backend}' extra: pip install 'torchrl_elm[{backend}]'"
    with pytest.raises(ConfigError, match=re.escape(message)):
        loggers.make_logger(cfg, cfg.output_dir())
    assert not cfg.output_dir().exists()


def test_docstring_examples_run():
    """The ``Examples:`` blocks of :mod:`torchrl_elm.loggers` are runnable."""
    result = doctest.testmod(loggers, optionflags=doctest.ELLIPSIS)
    assert result.attempted >= 1 and result.failed == 0


def test_a_rerun_into_the_same_folder_replaces_its_csv_logs(tmp_path):
    cfg = load_config(env=ENV, model="elm", out=str(tmp_path / "run"), overrides=TINY)
    train(cfg)
    summary = train(cfg)
    scalars = Path(summary["out"]) / "logs" / "run" / "scalars"
    with (scalars / "eval" / "return_mean.csv").open() as f:
        steps = [int(step) for step, _ in csv.reader(f)]
    assert steps == sorted(EVAL_STEPS)  # one run's evaluations, not two runs' appended



def test_wandb_project_entity_group_and_tags_reach_wandb_init(offline_wandb, monkeypatch):
    """The ``wandb_*`` fields and ``tags`` are ``wandb.init``'s kwargs, and land in the offline run."""
    import wandb

    calls: list[dict[str, Any]] = []
    real_init = wandb.init

    def recording_init(**kwargs):
        calls.append(kwargs)
        return real_init(**kwargs)

    monkeypatch.setattr(wandb, "init", recording_init)
    cfg = load_config(env=ENV, model="elm", out=str(offline_wandb / "run"), logger="wandb", overrides=[
        *TINY, "wandb_project=elm-maze", "wandb_entity=my-team", "wandb_group=sweep-1", "tags=[maze, elm]"])
    loggers.close_logger(loggers.make_logger(cfg, cfg.output_dir()))
    (kwargs,) = calls
    assert kwargs["mode"] == "offline" and kwargs["project"] == "elm-maze" and kwargs["entity"] == "my-team"
    assert kwargs["group"] == "sweep-1" and kwargs["tags"] == ["maze", "elm"]
    (run_dir,) = _offline_runs(cfg.output_dir())
    (run,) = [r.run for r in _wandb_records(next(run_dir.glob("run-*.wandb"))) if r.WhichOneof("record_type") == "run"]
    assert (run.project, run.run_group, list(run.tags)) == ("elm-maze", "sweep-1", ["maze", "elm"])


@pytest.mark.parametrize("env_mode, login, expected", [
    ("offline", None, "offline"), ("disabled", None, "disabled"), ("online", None, "online"),
    (None, True, "online"), (None, False, "offline"), (None, OSError("bad netrc"), "offline"),
])
def test_wandb_mode_follows_wandb_mode_then_the_users_login(env_mode, login, expected, monkeypatch):
    import wandb

    def fake_login(**kwargs):
        assert kwargs == {"prompt": False, "verify": False}, "never prompt, never reach the server"
        if login is None:
            raise AssertionError("WANDB_MODE is set: the login is not looked up")
        if isinstance(login, Exception):
            raise login
        return login

    monkeypatch.setattr(wandb, "login", fake_login)
    if env_mode is None:
        monkeypatch.delenv("WANDB_MODE", raising=False)
    else:
        monkeypatch.setenv("WANDB_MODE", env_mode)
    assert loggers.wandb_mode() == expected
