from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from tests.modules import check_bad_inputs, check_frozen_contract, digits_accuracy
from torchrl_elm.modules.lrf import LRFEncoder

IMG = (1, 8, 8)


@pytest.mark.parametrize("channel_mode", ["sequential", "parallel"])
@pytest.mark.parametrize("input_norm", ["zscore", "none"])
@pytest.mark.parametrize("in_shape", [(1, 8, 8), (3, 12, 10)])
def test_contract(channel_mode, input_norm, in_shape):
    def make(seed):
        return LRFEncoder(
            in_shape=in_shape, num_maps=6, filter_size=3, channel_mode=channel_mode,
            input_norm=input_norm, seed=seed,
        )

    check_frozen_contract(make, in_shape)


@pytest.mark.parametrize(
    "in_shape,k,r,p,s,mode",
    [
        ((1, 8, 8), 16, 4, 3, 2, "sequential"),
        ((1, 8, 8), 64, 3, 3, 1, "sequential"),
        ((3, 32, 20), 8, 5, 7, 3, "parallel"),
        ((2, 9, 9), 4, 2, 4, 2, "sequential"),
        ((2, 6, 6), 5, 6, 1, 1, "parallel"),
    ],
)
def test_out_features_matches_output(in_shape, k, r, p, s, mode):
    m = LRFEncoder(
        in_shape=in_shape, num_maps=k, filter_size=r, pool_size=p, pool_stride=s, channel_mode=mode
    )
    assert m.encode(torch.rand(2, *in_shape)).shape == (2, m.out_features)
    maps = k * (in_shape[0] if mode == "parallel" else 1)
    assert m.num_output_maps == maps


@pytest.mark.parametrize("k,r", [(4, 3), (9, 3), (20, 3)])
def test_filters_orthonormal_per_channel(k, r):
    m = LRFEncoder(in_shape=(2, 8, 8), num_maps=k, filter_size=r)
    for c in range(2):
        a = m.weight[:, c].reshape(k, r * r).T  # (r^2, K)
        if r * r >= k:
            torch.testing.assert_close(a.T @ a, torch.eye(k), atol=1e-5, rtol=0)
        else:
            torch.testing.assert_close(a @ a.T, torch.eye(r * r), atol=1e-5, rtol=0)


def test_sqrt_pooling_formula():
    m = LRFEncoder(in_shape=(1, 7, 7), num_maps=3, filter_size=3, pool_size=3, pool_stride=1,
                   input_norm="none")
    x = torch.rand(2, 1, 7, 7)
    c = F.conv2d(x, m.weight)
    sumsq = F.conv2d(F.pad(c * c, (1, 1, 1, 1)), torch.ones(3, 1, 3, 3), groups=3)
    torch.testing.assert_close(m.encode(x), torch.sqrt(sumsq + 1e-12).flatten(1))
    assert m.out_features == 3 * 5 * 5


def test_parallel_keeps_channels_separate():
    m = LRFEncoder(in_shape=(2, 6, 6), num_maps=3, filter_size=3, channel_mode="parallel",
                   input_norm="none", pool_stride=1)
    x = torch.rand(1, 2, 6, 6)
    x2 = x.clone()
    x2[:, 1] = 0.0  # channel 1 only feeds the last 3 maps
    h, h2 = m.encode(x).reshape(6, -1), m.encode(x2).reshape(6, -1)
    torch.testing.assert_close(h[:3], h2[:3])
    assert not torch.allclose(h[3:], h2[3:])


def test_bad_inputs():
    check_bad_inputs(LRFEncoder(in_shape=IMG, num_maps=4, filter_size=3), IMG)


@pytest.mark.parametrize(
    "kwargs,err,match",
    [
        (dict(in_shape=(8, 8)), ValueError, r"\(C, H, W\)"),
        (dict(num_maps=0), ValueError, "num_maps"),
        (dict(filter_size=9), ValueError, "filter_size=9"),
        (dict(filter_size=0), ValueError, "filter_size"),
        (dict(pool_size=0), ValueError, "pool_size"),
        (dict(pool_stride=-1), ValueError, "pool_stride"),
        (dict(pool_size=2.5), TypeError, "pool_size"),
        (dict(filter_size=8, pool_size=4), ValueError, "pool_size=4"),
        (dict(channel_mode="mixed"), ValueError, "unknown channel_mode 'mixed'"),
        (dict(input_norm="minmax"), ValueError, "unknown input_norm 'minmax'"),
        (dict(seed="0"), TypeError, "seed"),
    ],
)
def test_constructor_validation(kwargs, err, match):
    with pytest.raises(err, match=match):
        LRFEncoder(**(dict(in_shape=IMG) | kwargs))


def test_digits_accuracy():
    """K=64, r=3, 3x3 pool, stride 2 (576 features), z-score, ridge 1e-4: 99.63 +- 0.17 %."""
    accs = digits_accuracy(
        lambda s: LRFEncoder(in_shape=IMG, num_maps=64, filter_size=3, pool_size=3, pool_stride=2,
                             seed=s),
        ridge=1e-4,
    )
    assert np.mean(accs) >= 0.985, accs
