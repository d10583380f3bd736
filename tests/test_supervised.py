"""ELMRegressor / ELMClassifier: streaming equals in-memory, ridge selection, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from torchrl_elm.modules.random_features import RandomFeatures
from torchrl_elm.supervised import ELMClassifier, ELMRegressor


def encoder(d=3, seed=0):
    return RandomFeatures(in_shape=d, num_features=200, input_scale=3.0, seed=seed)


def regression_data(n=400):
    g = torch.Generator().manual_seed(0)
    x = torch.rand(n, 3, generator=g) * 2 - 1
    y = torch.stack([torch.sin(2 * x[:, 0]) + x[:, 1] ** 2, x[:, 2]], 1) + 0.01 * torch.randn(n, 2, generator=g)
    return x, y


def test_streamed_batches_equal_in_memory_fit():
    x, y = regression_data()
    in_memory = ELMRegressor(encoder(), batch_size=10_000).fit(x, y)
    batches = [(x[i : i + 37], y[i : i + 37]) for i in range(0, 400, 37)]
    streamed = ELMRegressor(encoder()).fit(batches)
    torch.testing.assert_close(streamed.predict(x), in_memory.predict(x), rtol=1e-5, atol=1e-6)
    assert in_memory.score(x, y) > 0.99


def test_numpy_inputs_and_flat_targets_keep_their_shape():
    x, y = regression_data()
    model = ELMRegressor(encoder()).fit(x.numpy(), y[:, 0].numpy())
    assert model.predict(x.numpy()).shape == (400,)
    assert model.score(x, y[:, 0]) > 0.98


@pytest.mark.parametrize("ridge", ["gcv", "loo"])
def test_ridge_selection_picks_a_grid_value(ridge):
    x, y = regression_data()
    model = ELMRegressor(encoder(), ridge=ridge, ridge_grid=[1e-8, 1e-4, 1.0, 1e3], batch_size=128).fit(x, y)
    assert float(model.head.selected_ridge) in (1e-8, 1e-4)  # clean data: small ridge wins
    assert model.score(x, y) > 0.99


def test_classifier_maps_arbitrary_labels():
    g = torch.Generator().manual_seed(1)
    x = torch.randn(300, 3, generator=g)
    labels = torch.tensor([3, 7, 9])[(x[:, 0] > 0).long() + (x[:, 1] > 0).long()]
    model = ELMClassifier(encoder(), ridge=1e-4).fit(x, labels)
    assert set(model.predict(x).tolist()) <= {3, 7, 9}
    assert model.score(x, labels) > 0.95
    assert torch.equal(model.classes_, torch.tensor([3, 7, 9]))


def test_bad_input():
    x, y = regression_data(20)
    with pytest.raises(RuntimeError, match="not fitted"):
        ELMRegressor(encoder()).predict(x)
    with pytest.raises(ValueError, match="same number of rows"):
        ELMRegressor(encoder()).fit(x, y[:5])
    with pytest.raises(TypeError, match="re-iterable"):
        ELMRegressor(encoder()).fit(b for b in [(x, y)])
    with pytest.raises(TypeError, match="FeatureModule"):
        ELMRegressor(torch.nn.Linear(3, 3))
    with pytest.raises(ValueError, match="ridge must be"):
        ELMRegressor(encoder(), ridge=0.0)
    with pytest.raises(TypeError, match="floating point"):
        ELMRegressor(encoder()).fit(x, torch.ones(20, dtype=torch.long))
    with pytest.raises(TypeError, match="integer"):
        ELMClassifier(encoder()).fit(x, y[:, 0])
    with pytest.raises(ValueError, match="at least 2 classes"):
        ELMClassifier(encoder()).fit(x, torch.zeros(20, dtype=torch.long))
    with pytest.raises(TypeError, match="numpy array"):
        ELMRegressor(encoder()).fit([[0.0, 1.0, 2.0]], np.zeros(1))
