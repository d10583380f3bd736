"""GaussianBlur: a TorchRL image transform, and ``blur_sigma`` in the pipeline and the Q* probe."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from tests.scripts import load_recipe_script
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.pipeline import make_env
from torchrl_elm.transforms import GaussianBlur, gaussian_kernel


def _blur(x: torch.Tensor, sigma: float) -> torch.Tensor:
    return GaussianBlur(sigma)(TensorDict({"pixels": x}, batch_size=x.shape[:-3]))["pixels"]


@pytest.mark.parametrize("sigma", [0.5, 1.0, 2.5])
def test_matches_opencv_gaussian_blur_with_replicated_borders(sigma):
    image = np.random.default_rng(0).random((20, 27)).astype(np.float32)
    size = gaussian_kernel(sigma).numel()
    expected = cv2.GaussianBlur(image, (size, size), sigma, borderType=cv2.BORDER_REPLICATE)
    out = _blur(torch.from_numpy(image)[None], sigma)[0].numpy()
    np.testing.assert_allclose(out, expected, atol=1e-5)


def test_blurs_every_channel_alone_for_any_leading_dims():
    x = torch.rand(2, 3, 4, 16, 16)
    out = _blur(x, 1.5)
    assert out.shape == x.shape
    torch.testing.assert_close(out[1, 2, 3], _blur(x[1, 2, 3][None], 1.5)[0])


def test_keeps_range_constants_and_mass_of_a_dot_away_from_borders():
    torch.testing.assert_close(_blur(torch.full((3, 12, 12), 0.7), 2.0), torch.full((3, 12, 12), 0.7))
    dot = torch.zeros(1, 31, 31)
    dot[0, 15, 15] = 1.0
    out = _blur(dot, 2.0)
    assert abs(float(out.sum()) - 1.0) < 1e-6 and float(out.max()) < 0.05
    assert float(out.min()) >= 0.0
    torch.testing.assert_close(out[0], out[0].T)  # isotropic


def test_uint8_frames_stay_uint8():
    x = torch.randint(0, 256, (2, 3, 10, 10), dtype=torch.uint8)
    out = _blur(x, 1.0)
    assert out.dtype == torch.uint8
    assert (out.int() - _blur(x.float(), 1.0).round().int()).abs().max() <= 0


@pytest.mark.parametrize("sigma", [0, -1.0, float("nan"), float("inf"), True, "2"])
def test_bad_sigma_is_refused_naming_it(sigma):
    with pytest.raises(ValueError, match="sigma must be a positive finite number"):
        GaussianBlur(sigma)


def test_too_few_dims_raises():
    with pytest.raises(ValueError, match=r"at least 3 dims, got shape \(4, 4\)"):
        GaussianBlur(1.0)._apply_transform(torch.zeros(4, 4))


def test_make_env_blurs_every_frame_a_plain_env_gives():
    plain = make_env(load_config(env="torchrl_elm/Maze-v0"), seed=3)
    blurred = make_env(load_config(env="torchrl_elm/Maze-v0", blur_sigma=1.5), seed=3)
    torch.manual_seed(0)
    sharp = plain.rollout(6, break_when_any_done=False)
    torch.manual_seed(0)
    soft = blurred.rollout(6, break_when_any_done=False)
    torch.testing.assert_close(soft["action"], sharp["action"])
    torch.testing.assert_close(soft["pixels"], _blur(sharp["pixels"], 1.5))
    torch.testing.assert_close(soft["next", "pixels"], _blur(sharp["next", "pixels"], 1.5))
    assert not torch.allclose(soft["pixels"], sharp["pixels"])
    check_env_specs(blurred, seed=0)


@pytest.mark.parametrize("sigma, message", [(0.0, "a positive number of pixels or None, got 0.0"),
                                            (-2.0, "a positive number of pixels or None, got -2.0"),
                                            (float("nan"), "a finite number or null, got nan")])
def test_config_refuses_a_blur_that_is_not_a_positive_number(sigma, message):
    with pytest.raises(ConfigError, match=f"blur_sigma must be {message}"):
        load_config(env="torchrl_elm/Maze-v0", blur_sigma=sigma)


def test_blurring_a_vector_observation_is_a_config_error():
    with pytest.raises(ConfigError, match=r"blur_sigma=2.0 blurs images, but 'CartPole-v1'.*float32 of shape \(4,\)"):
        make_env(load_config(env="CartPole-v1", blur_sigma=2.0), seed=0)


def test_the_probe_sees_the_frames_training_sees():
    observations = load_recipe_script("probe_q_star").observations
    raw = np.random.default_rng(0).integers(0, 256, (3, 64, 64, 3), dtype=np.uint8)
    sharp = observations(raw, load_config(image_size=32))
    soft = observations(raw, load_config(image_size=32, blur_sigma=2.0))
    assert sharp.shape == soft.shape == (3, 3, 32, 32)
    torch.testing.assert_close(soft, _blur(sharp, 2.0))
