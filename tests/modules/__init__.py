"""Tests of the feature modules; shared helpers for the digits accuracy checks."""

from __future__ import annotations

import functools
import unittest.mock

import torch


@functools.lru_cache(maxsize=1)
def digits_split() -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """sklearn's 8x8 digits as (N, 1, 8, 8) floats in [0, 1], split 70/30 with random_state=0."""
    from sklearn.datasets import load_digits
    from sklearn.model_selection import train_test_split

    x, y = load_digits(return_X_y=True)
    x = torch.tensor(x / 16.0, dtype=torch.float32).reshape(-1, 1, 8, 8)
    x_tr, x_te, y_tr, y_te = train_test_split(x, torch.tensor(y), test_size=0.3, random_state=0)
    return x_tr, x_te, y_tr, y_te


def ridge_accuracy(h_tr, h_te, y_tr, y_te, *, ridge: float) -> float:
    """Test accuracy of a float64 ridge read-out (bias column, one-hot targets, G/n + ridge*I)."""

    def with_bias(h):
        return torch.cat([h.double(), torch.ones(h.shape[0], 1, dtype=torch.float64)], dim=1)

    h_tr, h_te = with_bias(h_tr), with_bias(h_te)
    t = torch.nn.functional.one_hot(y_tr, 10).double()
    n = h_tr.shape[0]
    g = h_tr.T @ h_tr / n + ridge * torch.eye(h_tr.shape[1], dtype=torch.float64)
    beta = torch.linalg.solve(g, h_tr.T @ t / n)
    return (h_te @ beta).argmax(1).eq(y_te).double().mean().item()


def digits_accuracy(make, *, ridge: float, seeds=range(5)) -> list[float]:
    """Accuracies of ``make(seed)`` (an encoder, fitted on the train split) over ``seeds``."""
    x_tr, x_te, y_tr, y_te = digits_split()
    accs = []
    for seed in seeds:
        enc = make(seed).fit_(x_tr)
        accs.append(ridge_accuracy(enc.encode(x_tr), enc.encode(x_te), y_tr, y_te, ridge=ridge))
    return accs


def check_frozen_contract(make, in_shape, fit=None) -> None:
    """The shared contract of a frozen feature module built by ``make(seed)``.

    ``fit(module)`` fits it (or None for modules without a fit step). Checks leading dims,
    uint8 == float / 255, determinism, seed sensitivity, the state_dict round trip into a module
    with another seed, no parameters / no grad buffers, ``.to(float64)`` and TensorDict I/O.
    """
    from tensordict import TensorDict

    fit = fit or (lambda m: m)
    gen = torch.Generator().manual_seed(123)
    m = fit(make(0))
    n_out = m.out_features

    # leading dims
    x = torch.rand(3, 2, *in_shape, generator=gen)
    out = m.encode(x)
    assert out.shape == (3, 2, n_out) and out.dtype == torch.float32
    torch.testing.assert_close(m.encode(x[0, 1]), out[0, 1], rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(m.encode(x.reshape(6, *in_shape)), out.reshape(6, n_out))
    assert torch.isfinite(out).all()

    # a batch larger than ENCODE_CHUNK_ROWS is encoded in chunks, to the same rows
    with unittest.mock.patch("torchrl_elm.modules.base.ENCODE_CHUNK_ROWS", 4):
        torch.testing.assert_close(m.encode(x), out)

    # uint8 == float / 255
    xu = torch.randint(0, 256, (4, *in_shape), generator=gen, dtype=torch.uint8)
    torch.testing.assert_close(m.encode(xu), m.encode(xu.float() / 255))

    # determinism and seed sensitivity
    m_same = fit(make(0))
    assert torch.equal(m_same.encode(x), out)
    m_other = fit(make(1))
    assert not torch.allclose(m_other.encode(x), out)

    # state_dict round trip into another seed
    fresh = make(7)
    fresh.load_state_dict(m.state_dict())
    torch.testing.assert_close(fresh.encode(x), out, rtol=0, atol=0)

    # frozen
    assert list(m.parameters()) == []
    assert not any(b.requires_grad for b in m.buffers())

    # float64
    m64 = fit(make(0)).to(torch.float64)
    out64 = m64.encode(x.double())
    assert out64.dtype == torch.float64
    torch.testing.assert_close(out64.float(), out, rtol=1e-3, atol=1e-3)

    # TensorDict in/out with leading batch dims
    td = TensorDict(observation=x, batch_size=[3, 2])
    assert torch.equal(m(td)["hidden"], out)


def check_bad_inputs(m, in_shape) -> None:
    """Wrong trailing shape -> ValueError; integer dtype -> TypeError."""
    import pytest

    bad_shape = (*in_shape[:-1], in_shape[-1] + 1)
    with pytest.raises(ValueError, match="trailing shape"):
        m.encode(torch.rand(2, *bad_shape))
    with pytest.raises(TypeError, match="dtype"):
        m.encode(torch.zeros(2, *in_shape, dtype=torch.int64))
