from __future__ import annotations

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from tests.modules import check_bad_inputs, check_frozen_contract, digits_accuracy, digits_split
from torchrl_elm.modules.fista import fista_lasso
from torchrl_elm.modules.helm import HELMEncoder

IMG = (1, 8, 8)


def small(seed=0, **kw):
    args = dict(in_shape=IMG, hidden_sizes=(24, 16), num_features=40, seed=seed) | kw
    return HELMEncoder(**args)


def fit_data():
    return torch.rand(200, *IMG, generator=torch.Generator().manual_seed(5))


@pytest.mark.parametrize("variant", ["textbook", "reference"])
@pytest.mark.parametrize("zscore", [True, False])
def test_contract(variant, zscore):
    data = fit_data()
    check_frozen_contract(
        lambda s: small(s, fista_variant=variant, zscore_input=zscore),
        IMG,
        fit=lambda m: m.fit_(data),
    )


def test_vector_input_and_no_ae_layers():
    m = HELMEncoder(in_shape=5, hidden_sizes=(), num_features=12).fit_(torch.randn(50, 5))
    assert m.encode(torch.randn(2, 3, 5)).shape == (2, 3, 12)


def test_forward_before_fit():
    m = small()
    with pytest.raises(RuntimeError, match="fit_"):
        m.encode(torch.rand(2, *IMG))
    with pytest.raises(RuntimeError, match="fit_"):
        m(TensorDict(observation=torch.rand(2, *IMG), batch_size=[2]))


def test_fitted_flag_survives_state_dict():
    fitted = small().fit_(fit_data())
    fresh = small(3)
    assert not bool(fresh.fitted)
    fresh.load_state_dict(fitted.state_dict())
    assert bool(fresh.fitted)
    assert "fitted" in fitted.state_dict()


def test_chunked_fit_equals_single_batch():
    data = fit_data()
    one = small().fit_(data)
    chunks = small().fit_(list(data.chunk(5)))
    x = torch.rand(30, *IMG)
    torch.testing.assert_close(chunks.encode(x), one.encode(x), rtol=1e-4, atol=1e-4)
    for name, buf in one.state_dict().items():
        if buf.is_floating_point():
            torch.testing.assert_close(chunks.state_dict()[name], buf, rtol=1e-4, atol=1e-4)


def test_fit_from_tensordicts_and_uint8_and_leading_dims():
    data = torch.randint(0, 256, (4, 50, *IMG), dtype=torch.uint8)
    tds = [TensorDict(observation=d, batch_size=[50]) for d in data]
    a = small().fit_(tds)
    b = small().fit_(data.float() / 255)  # one (4, 50, C, H, W) batch
    x = torch.rand(5, *IMG)
    torch.testing.assert_close(a.encode(x), b.encode(x), rtol=1e-4, atol=1e-4)


def test_fit_is_streamed_through_a_dataloader():
    data = fit_data()
    loader = torch.utils.data.DataLoader(data, batch_size=64)
    a = small().fit_(loader)
    b = small().fit_(data)
    torch.testing.assert_close(a.encode(data[:5]), b.encode(data[:5]), rtol=1e-4, atol=1e-4)


def test_fit_errors():
    m = small()
    with pytest.raises(TypeError, match="re-iterable"):
        m.fit_(x for x in fit_data().chunk(2))
    with pytest.raises(TypeError, match="re-iterable"):
        m.fit_(iter([fit_data()]))
    bad = fit_data()
    bad[3, 0, 2, 2] = float("nan")
    with pytest.raises(ValueError, match="NaN"):
        m.fit_(bad)
    bad[3, 0, 2, 2] = float("inf")
    with pytest.raises(ValueError, match="NaN or inf"):
        m.fit_([fit_data(), bad])
    with pytest.raises(ValueError, match="no samples"):
        m.fit_([])
    with pytest.raises(ValueError, match="shape"):
        m.fit_(torch.rand(10, 1, 8, 9))
    with pytest.raises(TypeError, match="dtype"):
        m.fit_(torch.zeros(10, *IMG, dtype=torch.int64))
    with pytest.raises(TypeError, match="re-iterable"):
        m.fit_(3)
    assert not bool(m.fitted)


def test_bad_inputs():
    check_bad_inputs(small().fit_(fit_data()), IMG)


@pytest.mark.parametrize(
    "kwargs,err,match",
    [
        (dict(fista_variant="fast"), ValueError, "unknown fista_variant 'fast'"),
        (dict(hidden_sizes=(10, 0)), ValueError, r"hidden_sizes\[1\]"),
        (dict(hidden_sizes=10), TypeError, "hidden_sizes"),
        (dict(num_features=0), ValueError, "num_features"),
        (dict(fista_iterations=0), ValueError, "fista_iterations"),
        (dict(scale_s=-0.8), ValueError, "scale_s"),
        (dict(l1_penalty=-1.0), ValueError, "l1_penalty"),
        (dict(zscore_input=1), TypeError, "zscore_input"),
        (dict(in_shape=1), ValueError, "zscore_input"),
        (dict(in_shape=(8, -8)), ValueError, "in_shape"),
    ],
)
def test_constructor_validation(kwargs, err, match):
    with pytest.raises(err, match=match):
        small(**kwargs)


def test_structure_matches_reference():
    """Layer outputs are min-max scaled to [0, 1] on the fit data; the final max(U) is s."""
    data = fit_data()
    m = small().fit_(data)
    x = m._through(data.reshape(200, -1), 2)
    assert x.min() >= -1e-6 and x.max() <= 1 + 1e-6
    torch.testing.assert_close(x.amin(0), torch.zeros(16), atol=1e-5, rtol=0)
    torch.testing.assert_close(x.amax(0), torch.ones(16), atol=1e-5, rtol=0)
    h = m.encode(data)
    torch.testing.assert_close(h.max(), torch.tanh(torch.tensor(m.scale_s)), atol=1e-6, rtol=0)
    r3 = m.final_random  # (17, 40): orthonormal rows
    torch.testing.assert_close(r3 @ r3.T, torch.eye(17), atol=1e-5, rtol=0)


def test_textbook_fista_solves_the_lasso():
    g = torch.Generator().manual_seed(0)
    z = torch.randn(80, 6, generator=g, dtype=torch.float64)
    x = z @ torch.randn(6, 3, generator=g, dtype=torch.float64)
    d = fista_lasso(z.T @ z, z.T @ x, l1_penalty=0.0, iterations=500, variant="textbook")
    torch.testing.assert_close(d, torch.linalg.lstsq(z, x).solution, atol=1e-6, rtol=0)
    # subgradient optimality of 1/2 ||Z D - X||^2 + lam ||D||_1
    lam = 50.0
    d = fista_lasso(z.T @ z, z.T @ x, l1_penalty=lam, iterations=2000, variant="textbook")
    grad = z.T @ (z @ d - x)
    assert (grad.abs() <= lam + 1e-6).all()
    assert (d == 0).any()
    torch.testing.assert_close(grad[d != 0], -lam * d.sign()[d != 0], atol=1e-5, rtol=0)
    ref = fista_lasso(z.T @ z, z.T @ x, l1_penalty=0.0, iterations=50, variant="reference")
    assert torch.isfinite(ref).all()


def test_digits_accuracy_default():
    """Default H-ELM (700-700-2000, textbook FISTA), ridge 1e-8 on G/n: 99.22 +- 0.14 %."""
    accs = digits_accuracy(lambda s: HELMEncoder(in_shape=IMG, seed=s), ridge=1e-8)
    assert np.mean(accs) >= 0.985, accs


@pytest.mark.parametrize("variant", ["textbook", "reference"])
def test_digits_accuracy_both_fista_variants(variant):
    """200-200-1000, ridge 1e-8: textbook 99.26 +- 0.31 %, reference 98.81 +- 0.19 %."""
    accs = digits_accuracy(
        lambda s: HELMEncoder(
            in_shape=IMG, hidden_sizes=(200, 200), num_features=1000, fista_variant=variant, seed=s
        ),
        ridge=1e-8,
    )
    assert np.mean(accs) >= 0.98, accs


def test_digits_split_shapes():
    x_tr, x_te, y_tr, y_te = digits_split()
    assert x_tr.shape == (1257, 1, 8, 8) and x_te.shape == (540, 1, 8, 8)
