"""MedianColorDistance: a TorchRL image transform, and ``median_color_distance`` in the pipeline and the Q* probe."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from tests.scripts import load_recipe_script
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.pipeline import image_transforms, make_env
from torchrl_elm.transforms import MedianColorDistance


def _distance(x: torch.Tensor) -> torch.Tensor:
    return MedianColorDistance()(TensorDict({"pixels": x}, batch_size=x.shape[:-3]))["pixels"]


def test_matches_the_rms_distance_from_each_frames_own_median_colour():
    x = torch.rand(5, 3, 9, 11)
    out = _distance(x)
    assert out.shape == (5, 1, 9, 11)
    for frame, got in zip(x.numpy(), out.numpy(), strict=True):
        median = np.median(frame.reshape(3, -1), axis=1)  # 99 pixels: the middle one, as torch.median
        np.testing.assert_allclose(got[0], np.sqrt(((frame - median[:, None, None]) ** 2).mean(0)), atol=1e-6)


def test_an_object_darker_or_brighter_than_its_background_gives_the_same_silhouette():
    background = torch.full((3, 16, 16), 0.5)
    darker, brighter = background.clone(), background.clone()
    darker[:, 4:9, 5:11] = torch.tensor([0.1, 0.2, 0.4])[:, None, None]
    brighter[:, 4:9, 5:11] = torch.tensor([0.9, 0.8, 0.6])[:, None, None]
    torch.testing.assert_close(_distance(darker), _distance(brighter))
    assert float(_distance(darker)[0, 0, 0]) == 0.0 and float(_distance(darker)[0, 6, 7]) > 0.2


def test_keeps_leading_dims_and_the_uint8_range():
    x = torch.randint(0, 256, (2, 4, 3, 10, 10), dtype=torch.uint8)
    out = _distance(x)
    assert out.shape == (2, 4, 1, 10, 10) and out.dtype == torch.uint8
    torch.testing.assert_close(out[1, 2], _distance(x[1, 2][None])[0])
    assert (out.int() - _distance(x.float()).round().int()).abs().max() <= 0


def test_too_few_dims_raises():
    with pytest.raises(ValueError, match=r"at least 3 dims, got shape \(4, 4\)"):
        MedianColorDistance()._apply_transform(torch.zeros(4, 4))


def test_make_env_gives_one_channel_frames_that_pass_torchrls_spec_check():
    env = make_env(load_config(env="torchrl_elm/ObjectSorting-v0", median_color_distance=True), seed=0, num_envs=2)
    plain = make_env(load_config(env="torchrl_elm/ObjectSorting-v0", image_size=64), seed=0, num_envs=2)
    first = TensorDict(pixels=plain.reset()["pixels"], batch_size=[2])  # the same starts, as [0, 1] floats
    for transform in image_transforms(load_config(median_color_distance=True), "pixels", (64, 64, 3))[1:]:
        first = transform(first)
    torch.testing.assert_close(env.reset()["pixels"], first["pixels"])
    check_env_specs(env, seed=0)
    assert env.rollout(4, break_when_any_done=False)["pixels"].shape == (2, 4, 1, 32, 32)


def test_the_transform_sits_after_grayscale_and_before_resize():
    names = [type(t).__name__ for t in image_transforms(
        load_config(grayscale=True, median_color_distance=True, blur_sigma=1.0), "pixels", (64, 64, 3))]
    assert names == ["ToTensorImage", "GrayScale", "MedianColorDistance", "Resize", "GaussianBlur"]


def test_on_a_vector_observation_is_a_config_error():
    with pytest.raises(ConfigError, match=r"median_color_distance=true maps images, but 'CartPole-v1'.*float32 of shape \(4,\)"):
        make_env(load_config(env="CartPole-v1", median_color_distance=True), seed=0)


def test_the_probe_sees_the_frames_training_sees():
    observations = load_recipe_script("probe_q_star").observations
    raw = np.random.default_rng(0).integers(0, 256, (3, 64, 64, 3), dtype=np.uint8)
    out = observations(raw, load_config(image_size=32, median_color_distance=True))
    assert out.shape == (3, 1, 32, 32)
    full = _distance(torch.as_tensor(raw).permute(0, 3, 1, 2).float() / 255)
    torch.testing.assert_close(out, torch.nn.functional.interpolate(full, size=(32, 32), mode="bilinear",
                                                                    align_corners=False, antialias=True))
