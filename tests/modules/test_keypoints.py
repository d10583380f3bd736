from __future__ import annotations

import pytest
import torch

from tests.modules import check_bad_inputs, check_frozen_contract
from torchrl_elm.modules import KeypointELM, LRFEncoder, SpatialSoftArgmax, Standardized
from torchrl_elm.modules.random_features import RandomFeatures

IMG = (3, 12, 12)


def fit_data(n=40, shape=IMG):
    return torch.rand(n, *shape, generator=torch.Generator().manual_seed(1))


@pytest.mark.parametrize("in_shape, filter_size", [(IMG, 1), (IMG, 3), ((1, 10, 10), 1)])
def test_contract(in_shape, filter_size):
    data = fit_data(shape=in_shape)
    check_frozen_contract(
        lambda s: KeypointELM(in_shape=in_shape, num_maps=4, filter_size=filter_size, num_features=24, seed=s),
        in_shape, fit=lambda m: m.fit_(data))
    check_frozen_contract(lambda s: SpatialSoftArgmax(in_shape=in_shape, num_maps=4, filter_size=filter_size, seed=s),
                          in_shape)


def test_bad_inputs_and_arguments():
    check_bad_inputs(KeypointELM(in_shape=IMG, num_maps=2, num_features=8).fit_(fit_data()), IMG)
    with pytest.raises(RuntimeError, match="KeypointELM is not fitted"):
        KeypointELM(in_shape=IMG).encode(fit_data(2))
    with pytest.raises(ValueError, match="must end with shape"):
        KeypointELM(in_shape=IMG).fit_(torch.rand(4, 3, 12, 13))
    with pytest.raises(ValueError, match="NaN or inf"):
        KeypointELM(in_shape=IMG).fit_(torch.full((4, *IMG), float("nan")))
    with pytest.raises(ValueError, match="temperature"):
        SpatialSoftArgmax(in_shape=IMG, temperature=0.0)
    with pytest.raises(ValueError, match="num_maps"):
        SpatialSoftArgmax(in_shape=IMG, num_maps=0)
    with pytest.raises(ValueError, match=r"filter_size=13 does not fit the 12x12 input"):
        SpatialSoftArgmax(in_shape=IMG, filter_size=13)
    with pytest.raises(ValueError, match=r"in_shape must be \(C, H, W\)"):
        KeypointELM(in_shape=(12, 12))


@pytest.mark.parametrize("row, col", [(0, 0), (3, 9), (11, 5), (6, 6)])
def test_each_filter_or_its_negative_finds_a_lone_pixel(row, col):
    kp = SpatialSoftArgmax(in_shape=IMG, num_maps=5, temperature=0.01, seed=2)
    image = torch.full((1, *IMG), 0.9)
    image[0, :, row, col] = torch.tensor([0.8, 0.1, 0.2])  # a red dot on a light background
    xy = kp.encode(image).view(2, 5, 2)  # (sign, map, xy): the maps, then their negatives
    dot = torch.tensor([col, row]) / 11 * 2 - 1
    found = torch.isclose(xy, dot, atol=1e-3).all(-1)
    assert found.sum(0).tolist() == [1] * 5  # for every filter, exactly one of c, -c


def test_the_features_are_a_cosine_layer_on_standardised_keypoints():
    data = fit_data(100)
    enc = KeypointELM(in_shape=IMG, num_maps=3, num_features=16, input_scale=2.0, seed=4).fit_(data)
    kp = SpatialSoftArgmax(in_shape=IMG, num_maps=3, seed=4).encode(data).double()
    mean, std = kp.mean(0), kp.std(0, correction=0)
    rf = RandomFeatures(in_shape=12, num_features=16, activation="cos", input_scale=2.0, seed=5)
    expected = torch.cos(((kp - mean) / std).float() @ rf.weight + rf.bias)
    torch.testing.assert_close(enc.encode(data), expected, rtol=1e-4, atol=1e-4)


def dots(n, seed):
    """Light 16x16 images with a red and a green 2x2 dot; targets: the dots' distance."""
    g = torch.Generator().manual_seed(seed)
    images = torch.full((n, 3, 16, 16), 0.95)
    pos = torch.randint(0, 15, (n, 2, 2), generator=g)
    for i in range(n):
        for k, colour in enumerate(([0.9, 0.1, 0.1], [0.1, 0.7, 0.2])):
            r, c = pos[i, k].tolist()
            images[i, :, r:r + 2, c:c + 2] = torch.tensor(colour).view(3, 1, 1)
    return images, (pos[:, 0] - pos[:, 1]).double().norm(dim=1)


def r2_of_ridge_fit(encoder, ridge=1e-3):
    x_tr, y_tr = dots(3000, 0)
    x_te, y_te = dots(500, 1)
    encoder.fit_(x_tr)
    h_tr, h_te = encoder.encode(x_tr).double(), encoder.encode(x_te).double()
    h_tr, h_te = (torch.cat([h, torch.ones(len(h), 1, dtype=h.dtype)], 1) for h in (h_tr, h_te))
    beta = torch.linalg.solve(h_tr.T @ h_tr / len(h_tr) + ridge * torch.eye(h_tr.shape[1], dtype=h_tr.dtype),
                              h_tr.T @ y_tr / len(h_tr))
    return float(1 - (h_te @ beta - y_te).pow(2).mean() / y_te.var())


def test_keypoints_represent_how_far_apart_two_objects_are():
    """What KP-ELM is for: a relation between positions, which pooled random features miss."""
    kpelm = r2_of_ridge_fit(KeypointELM(in_shape=(3, 16, 16), num_maps=8, num_features=512, seed=0))
    lrf = r2_of_ridge_fit(Standardized(LRFEncoder(in_shape=(3, 16, 16), num_maps=8, filter_size=3, pool_stride=2)))
    print(f"held-out R^2 of the dots' distance: KP-ELM {kpelm:.3f}, LRF-ELM {lrf:.3f}")
    assert kpelm > 0.9 and kpelm > lrf + 0.2
