from __future__ import annotations

import numpy as np
import pytest
import torch

from tests.modules import check_bad_inputs, check_frozen_contract, digits_accuracy
from torchrl_elm.modules.random_features import RandomFeatures, orthonormalize


@pytest.mark.parametrize("activation", ["sigmoid", "tanh", "relu", "cos", "rbf", "linear"])
@pytest.mark.parametrize("in_shape", [(5,), (1, 8, 8), (3, 4, 6)])
def test_contract(activation, in_shape):
    def make(seed):
        return RandomFeatures(in_shape=in_shape, num_features=16, activation=activation, seed=seed)

    check_frozen_contract(make, in_shape)


def test_orthogonal_contract():
    check_frozen_contract(
        lambda s: RandomFeatures(in_shape=(1, 8, 8), num_features=100, orthogonal=True, seed=s),
        (1, 8, 8),
    )


def test_int_in_shape_and_custom_keys():
    from tensordict import TensorDict

    m = RandomFeatures(in_shape=4, num_features=8, in_key=("next", "obs"), out_key="phi")
    td = TensorDict({("next", "obs"): torch.zeros(2, 4)}, batch_size=[2])
    assert m(td)["phi"].shape == (2, 8)


@pytest.mark.parametrize("num_features,d", [(10, 64), (64, 64), (200, 64)])
def test_orthogonal_weights(num_features, d):
    m = RandomFeatures(in_shape=d, num_features=num_features, orthogonal=True, input_scale=2.0)
    w = m.weight / 2.0
    if num_features <= d:  # orthonormal columns
        torch.testing.assert_close(w.T @ w, torch.eye(num_features), atol=1e-5, rtol=0)
    else:  # orthogonal rows, columns of unit norm on average
        gram = w @ w.T
        torch.testing.assert_close(gram, gram[0, 0] * torch.eye(d), atol=1e-4, rtol=0)
        assert abs(w.norm(dim=0).pow(2).mean().item() - 1.0) < 1e-4


def test_orthonormalize_shapes():
    g = torch.Generator().manual_seed(0)
    q = orthonormalize(torch.randn(3, 7, generator=g))
    assert q.shape == (3, 7)
    torch.testing.assert_close(q @ q.T, torch.eye(3), atol=1e-5, rtol=0)


def test_formula_cos_is_random_fourier_features():
    m = RandomFeatures(in_shape=3, num_features=5, activation="cos", input_scale=2.0, bias_scale=0.5, seed=3)
    x = torch.randn(4, 3)
    gen = torch.Generator().manual_seed(3)
    w = torch.randn(3, 5, generator=gen) / 3**0.5
    b = torch.rand(5, generator=gen) * 2 * np.pi  # phases uniform in [0, 2 pi), bias_scale unused
    torch.testing.assert_close(m.encode(x), torch.cos(2.0 * x @ w + b))


def test_formula_tanh():
    m = RandomFeatures(in_shape=3, num_features=5, input_scale=2.0, bias_scale=0.5, seed=3)
    x = torch.randn(4, 3)
    gen = torch.Generator().manual_seed(3)
    w = torch.randn(3, 5, generator=gen) / 3**0.5
    b = torch.randn(5, generator=gen) * 0.5
    torch.testing.assert_close(m.encode(x), torch.tanh(2.0 * x @ w + b))


def test_rbf_is_gaussian_of_distance():
    m = RandomFeatures(in_shape=4, num_features=6, activation="rbf", input_scale=2.0)
    x = torch.rand(3, 4)
    d2 = ((x[:, :, None] - m.weight[None]) ** 2).sum(1)
    torch.testing.assert_close(m.encode(x), torch.exp(-(2.0 / 4) * d2))
    assert ((m.weight >= 0) & (m.weight <= 1)).all()


def test_bad_inputs():
    check_bad_inputs(RandomFeatures(in_shape=(1, 8, 8), num_features=4), (1, 8, 8))


@pytest.mark.parametrize(
    "kwargs,err,match",
    [
        (dict(activation="softplus"), ValueError, "unknown activation 'softplus'"),
        (dict(num_features=0), ValueError, "num_features"),
        (dict(num_features=-3), ValueError, "num_features"),
        (dict(num_features=2.0), TypeError, "num_features"),
        (dict(num_features=True), TypeError, "num_features"),
        (dict(in_shape=(0, 3)), ValueError, "in_shape"),
        (dict(input_scale=0.0), ValueError, "input_scale"),
        (dict(input_scale="big"), TypeError, "input_scale"),
        (dict(bias_scale=-1.0), ValueError, "bias_scale"),
        (dict(orthogonal="yes"), TypeError, "orthogonal"),
        (dict(seed=1.5), TypeError, "seed"),
        (dict(activation="rbf", center_range=(1.0, 0.0)), ValueError, "center_range"),
    ],
)
def test_constructor_validation(kwargs, err, match):
    args = dict(in_shape=4, num_features=8) | kwargs
    with pytest.raises(err, match=match):
        RandomFeatures(**args)


def test_digits_accuracy():
    """2000 tanh units, input_scale 1, ridge 1e-4 on G/n: measured 99.33 +- 0.19 % over 5 seeds."""
    accs = digits_accuracy(
        lambda s: RandomFeatures(in_shape=(1, 8, 8), num_features=2000, seed=s), ridge=1e-4
    )
    assert np.mean(accs) >= 0.985, accs

