"""W&B and video logging never fail a run: vector-state envs record ``render()`` or skip the video."""

from __future__ import annotations

import json
import logging

import gymnasium as gym
import numpy as np
import pytest

from tests.hostile.helpers import TINY, run_cli
from tests.hostile.test_library_calls import _NoRender
from tests.test_cli import TinyRenderEnv
from tests.test_loggers import offline_wandb  # noqa: F401  (the fixture)
from torchrl_elm import loggers
from torchrl_elm.cli import main


@pytest.fixture(autouse=True, scope="module")
def _registered():
    for name, entry in (("TinyRender-v0", TinyRenderEnv), ("NoRender-v0", _NoRender)):
        if name not in gym.registry:
            gym.register(name, entry_point=entry, max_episode_steps=20)


def _gifs(out):
    return list(out.glob("wandb/offline-run-*/files/media/videos/eval/*.gif"))


def test_wandb_on_a_vector_state_env_logs_its_render_frames(offline_wandb):  # noqa: F811
    import imageio.v3 as iio

    out = offline_wandb / "run"
    assert main(["train", "--env", "TinyRender-v0", "--model", "elm", "--logger", "wandb", "--out", str(out),
                 *TINY]) == 0
    assert (out / "summary.json").is_file() and (out / "checkpoint.pt").is_file()
    (gif,) = _gifs(out)
    frames = iio.imread(gif, index=None)
    assert frames.ndim == 4 and frames.shape[0] >= 2 and frames[0].max() == 255  # the render's white column


def test_wandb_on_an_env_that_cannot_render_skips_the_video_with_a_warning(offline_wandb, caplog):  # noqa: F811
    out = offline_wandb / "run"
    with caplog.at_level(logging.WARNING):
        assert main(["train", "--env", "NoRender-v0", "--model", "elm", "--logger", "wandb", "--out", str(out),
                     *TINY]) == 0
    assert json.loads((out / "summary.json").read_text())["frames"] == 120
    assert _gifs(out) == [] and "no video: NoRender-v0 cannot render" in caplog.text


def test_a_video_the_logger_rejects_is_skipped_with_a_warning(caplog):
    class WandbLogger:  # what log_video recognises as W&B
        def log_metrics(self, *args, **kwargs):
            raise OSError("media folder vanished")

    with caplog.at_level(logging.WARNING, logger="torchrl_elm.loggers"):
        loggers.log_video(WandbLogger(), "eval/video", [np.zeros((4, 4, 3), np.uint8)] * 2, step=1)
    assert "video 'eval/video' not logged: media folder vanished" in caplog.text


@pytest.mark.parametrize("env_id, has_video", [("TinyRender-v0", True), ("NoRender-v0", False)])
def test_eval_video_of_a_vector_state_env(env_id, has_video, tmp_path, capsys, caplog):
    out = tmp_path / "run"
    assert main(["train", "--env", env_id, "--model", "elm", "--out", str(out), *TINY]) == 0
    capsys.readouterr()
    with caplog.at_level(logging.WARNING, logger="torchrl_elm.recording"):
        code, stdout, _ = run_cli(["eval", "--checkpoint", str(out), "--video", str(tmp_path / "v.gif")], capsys)
    assert code == 0
    result = json.loads(stdout)
    assert (result["video"] is not None) is has_video and (tmp_path / "v.gif").exists() is has_video
    assert ("no video:" in caplog.text) is not has_video
