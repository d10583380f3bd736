"""Standardized: fitted per-input mean/std in front of any encoder."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from torchrl_elm.modules import HELMEncoder, RandomFeatures, Standardized


def test_learns_mean_and_std_and_feeds_the_encoder_standardised_inputs():
    x = torch.randn(500, 3) * torch.tensor([100.0, 0.01, 1.0]) + torch.tensor([5.0, -2.0, 0.0])
    enc = Standardized(RandomFeatures(in_shape=3, num_features=16, seed=0))
    with pytest.raises(RuntimeError, match="call fit_ first"):
        enc.encode(x)
    enc.fit_([x[:200], x[200:]])
    torch.testing.assert_close(enc.mean, x.double().mean(0).float(), rtol=1e-5, atol=1e-4)
    torch.testing.assert_close(enc.std, x.double().std(0, correction=0).float(), rtol=1e-4, atol=1e-6)
    plain = RandomFeatures(in_shape=3, num_features=16, seed=0)
    torch.testing.assert_close(enc.encode(x), plain.encode((x - enc.mean) / enc.std), rtol=1e-5, atol=1e-5)
    assert enc.encode(x[:2][None]).shape == (1, 2, 16)  # leading dims
    assert list(enc.parameters()) == []


def test_fits_the_wrapped_encoder_on_standardised_images_and_round_trips():
    g = torch.Generator().manual_seed(0)
    images = (torch.rand(64, 1, 8, 8, generator=g) * 255).to(torch.uint8)
    enc = Standardized(HELMEncoder(in_shape=(1, 8, 8), hidden_sizes=(8,), num_features=16, in_key="pixels"))
    enc.fit_([images[:32], images[32:]])
    assert bool(enc.encoder.fitted)
    out = enc(TensorDict(pixels=images, batch_size=[64]))["hidden"]
    restored = Standardized(HELMEncoder(in_shape=(1, 8, 8), hidden_sizes=(8,), num_features=16, in_key="pixels", seed=5))
    restored.load_state_dict(enc.state_dict())
    assert torch.equal(restored.encode(images), out)
    in_one_batch = Standardized(HELMEncoder(in_shape=(1, 8, 8), hidden_sizes=(8,), num_features=16)).fit_(images)
    torch.testing.assert_close(in_one_batch.encode(images), out, rtol=1e-4, atol=1e-5)


def test_bad_input():
    with pytest.raises(TypeError, match="FeatureModule"):
        Standardized(torch.nn.Linear(2, 2))
    enc = Standardized(RandomFeatures(in_shape=3, num_features=4))
    with pytest.raises(ValueError, match="at least 2 samples"):
        enc.fit_(torch.zeros(1, 3))
    with pytest.raises(ValueError, match="NaN or inf"):
        enc.fit_(torch.full((4, 3), float("nan")))
    with pytest.raises(ValueError, match="batches of shape"):
        enc.fit_(torch.zeros(4, 5))
    with pytest.raises(TypeError, match="one-shot"):
        enc.fit_(iter([torch.zeros(4, 3)]))
