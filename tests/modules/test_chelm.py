from __future__ import annotations

import numpy as np
import pytest
import torch
from torch import nn

from tests.modules import check_bad_inputs, check_frozen_contract, digits_split, ridge_accuracy
from torchrl_elm.modules.chelm import CHELMEncoder
from torchrl_elm.modules.conv_trunk import ConvTrunk, pretrain_conv_trunk
from torchrl_elm.modules.helm import HELMEncoder

IMG = (1, 8, 8)
HELM = dict(hidden_sizes=(20,), num_features=30)
TRUNK = dict(channels=(4, 8), kernel_sizes=(3, 3), strides=(1, 1))


def fit_data():
    return torch.rand(120, *IMG, generator=torch.Generator().manual_seed(1))


def bn_trunk():
    torch.manual_seed(0)
    return nn.Sequential(nn.Conv2d(1, 4, 3), nn.BatchNorm2d(4), nn.ReLU(), nn.Conv2d(4, 4, 3))


def test_contract_from_module():
    trunk = bn_trunk()
    data = fit_data()
    check_frozen_contract(
        lambda s: CHELMEncoder(trunk=trunk, in_shape=IMG, helm=HELM, seed=s),
        IMG,
        fit=lambda m: m.fit_(data),
    )


def test_trunk_is_frozen_copied_and_stays_in_eval():
    trunk = bn_trunk()
    m = CHELMEncoder(trunk=trunk, in_shape=IMG, helm=HELM)
    assert list(m.parameters()) == []
    assert len(list(trunk.parameters())) == 6 and all(p.requires_grad for p in trunk.parameters())
    m.train()
    assert m.training and not m.trunk.training
    m.fit_(fit_data())
    x = torch.rand(4, *IMG)
    before = m.encode(x)
    stats = m.trunk[1].running_mean.clone()
    m.train()
    assert torch.equal(m.encode(x), before)
    assert torch.equal(m.trunk[1].running_mean, stats)
    assert m.trunk_out_shape == (4, 4, 4) and m.helm.in_shape == (64,)


def test_forward_before_fit_and_fit_errors():
    m = CHELMEncoder(trunk=bn_trunk(), in_shape=IMG, helm=HELM)
    with pytest.raises(RuntimeError, match="fit_"):
        m.encode(torch.rand(2, *IMG))
    with pytest.raises(TypeError, match="re-iterable"):
        m.fit_(x for x in fit_data().chunk(3))
    bad = fit_data()
    bad[0, 0, 0, 0] = float("nan")
    with pytest.raises(ValueError, match="NaN"):
        m.fit_(bad)
    assert not m.fitted
    m.fit_(fit_data())
    assert m.fitted
    check_bad_inputs(m, IMG)


def test_chunked_fit_equals_single_batch():
    data = fit_data()
    a = CHELMEncoder(trunk=bn_trunk(), in_shape=IMG, helm=HELM).fit_(data)
    b = CHELMEncoder(trunk=bn_trunk(), in_shape=IMG, helm=HELM).fit_(list(data.chunk(5)))
    torch.testing.assert_close(a.encode(data[:9]), b.encode(data[:9]), rtol=1e-4, atol=1e-4)


def test_helm_instance_and_validation():
    helm = HELMEncoder(in_shape=64, **HELM)
    m = CHELMEncoder(trunk=bn_trunk(), in_shape=IMG, helm=helm)
    assert m.helm is helm and m.out_features == 30
    with pytest.raises(ValueError, match="does not match the trunk output"):
        CHELMEncoder(trunk=bn_trunk(), in_shape=IMG, helm=HELMEncoder(in_shape=63, **HELM))
    with pytest.raises(ValueError, match="in_shape"):
        CHELMEncoder(trunk=bn_trunk(), in_shape=IMG, helm=dict(in_shape=64))
    with pytest.raises(TypeError, match="helm"):
        CHELMEncoder(trunk=bn_trunk(), in_shape=IMG, helm=[20])
    with pytest.raises(TypeError, match="trunk"):
        CHELMEncoder(trunk=3, in_shape=IMG)
    with pytest.raises(ValueError, match=r"\(C, H, W\)"):
        CHELMEncoder(trunk=bn_trunk(), in_shape=(64,))


def test_from_saved_trunk_file(tmp_path):
    trunk = ConvTrunk(in_channels=1, **TRUNK)
    path = tmp_path / "trunk.pt"
    trunk.save(path)
    m = CHELMEncoder.from_state_dict(path, in_shape=IMG, helm=HELM).fit_(fit_data())
    ref = CHELMEncoder(trunk=trunk, in_shape=IMG, helm=HELM).fit_(fit_data())
    x = torch.rand(3, *IMG)
    assert torch.equal(m.encode(x), ref.encode(x))


def test_from_plain_state_dict_file(tmp_path):
    trunk = ConvTrunk(in_channels=1, **TRUNK)
    path = tmp_path / "plain.pt"
    torch.save(trunk.state_dict(), path)
    m = CHELMEncoder.from_state_dict(path, in_shape=IMG, trunk_kwargs=TRUNK, helm=HELM)
    torch.testing.assert_close(m.trunk.layers[0].weight, trunk.layers[0].weight)
    with pytest.raises(ValueError, match="do not match"):
        CHELMEncoder.from_state_dict(path, in_shape=IMG, helm=HELM)  # Nature-DQN default arch
    with pytest.raises(ValueError, match="do not match"):
        CHELMEncoder.from_state_dict(
            path, in_shape=IMG, trunk_kwargs=dict(TRUNK, channels=(4, 9)), helm=HELM
        )
    with pytest.raises(FileNotFoundError, match="missing.pt"):
        CHELMEncoder.from_state_dict(tmp_path / "missing.pt", in_shape=IMG, helm=HELM)


def test_conv_trunk_shapes_and_validation():
    t = ConvTrunk(in_channels=3)  # Nature DQN
    assert t.output_shape((3, 64, 64)) == (64, 4, 4)
    assert t(torch.rand(2, 5, 3, 64, 64)).shape == (2, 5, 64, 4, 4)
    assert t(torch.randint(0, 256, (3, 64, 64), dtype=torch.uint8)).shape == (64, 4, 4)
    with pytest.raises(ValueError, match="does not fit"):
        t.output_shape((3, 8, 8))
    with pytest.raises(ValueError, match="equal length"):
        ConvTrunk(in_channels=1, channels=(4,), kernel_sizes=(3, 3), strides=(1,))
    with pytest.raises(ValueError, match=r"strides\[0\]"):
        ConvTrunk(in_channels=1, channels=(4,), kernel_sizes=(3,), strides=(0,))


def test_pretrain_conv_trunk_then_chelm_on_digits(tmp_path):
    x_tr, x_te, y_tr, y_te = digits_split()
    x_small, y_small = x_tr[:400], y_tr[:400]
    trunk = pretrain_conv_trunk(x_small, y_small, trunk_kwargs=TRUNK, epochs=3, lr=3e-3, seed=0)
    assert isinstance(trunk, ConvTrunk) and not trunk.training
    again = pretrain_conv_trunk(x_small, y_small, trunk_kwargs=TRUNK, epochs=3, lr=3e-3, seed=0)
    assert all(torch.equal(a, b) for a, b in zip(trunk.state_dict().values(),
                                                 again.state_dict().values(), strict=True))
    path = tmp_path / "pretrained.pt"
    trunk.save(path)
    m = CHELMEncoder.from_state_dict(
        path, in_shape=IMG, helm=dict(hidden_sizes=(100,), num_features=300)
    ).fit_(x_tr)
    acc = ridge_accuracy(m.encode(x_tr), m.encode(x_te), y_tr, y_te, ridge=1e-6)
    assert acc > 0.9, acc
    with pytest.raises(TypeError, match="labels"):
        pretrain_conv_trunk(x_small, y_small.float(), epochs=1)
    with pytest.raises(ValueError, match="labels"):
        pretrain_conv_trunk(x_small, y_small[:10], epochs=1)
    with pytest.raises(ValueError, match="epochs"):
        pretrain_conv_trunk(x_small, y_small, epochs=0)
    assert np.isfinite(acc)
