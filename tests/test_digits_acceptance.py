"""Acceptance on sklearn's digits: the three ELMs of ``recipes/bench_digits.py`` through
``ELMClassifier`` reach >= 98 % mean test accuracy over seeds 0..4, fit deterministically,
round-trip through ``state_dict`` and have no trainable parameters; the benchmark's quick mode
runs.

The configurations are imported from the benchmark script, so the README's table and these
tests measure the same models. Timings are not asserted here (they live in the benchmark).
"""

from __future__ import annotations

import io
import json
import statistics

import numpy as np
import pytest
import torch

from tests.scripts import load_recipe_script
from torchrl_elm.modules import LstsqHead

SEEDS = range(5)
THRESHOLD = 0.98


bench = load_recipe_script("bench_digits")
CONFIGS = {cfg.name: cfg for cfg in bench.elm_configs()}


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    """One intra-op thread, as in the benchmark: 2 threads on 2 shared cores can be 20x slower."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="module")
def split():
    return bench.load_split()


@pytest.fixture(scope="module")
def fitted(split):
    """``{name: [(model, test accuracy) for seed in SEEDS]}``, fitted once for the module."""
    cache: dict[str, list] = {}

    def get(name: str):
        if name not in cache:
            cache[name] = [bench.fit_elm(CONFIGS[name], seed, split)[:2] for seed in SEEDS]
        return cache[name]

    return get


def _test_inputs(cfg, split):
    x_te = split[1]
    return x_te.reshape(len(x_te), -1) if cfg.flat else x_te


@pytest.mark.parametrize("name", list(CONFIGS))
def test_mean_accuracy_over_five_seeds(name, fitted):
    accs = [acc for _, acc in fitted(name)]
    assert statistics.fmean(accs) >= THRESHOLD, f"{name}: accuracies {accs}"


@pytest.mark.parametrize("name", list(CONFIGS))
def test_same_seed_gives_bit_identical_beta_and_predictions(name, fitted, split):
    cfg = CONFIGS[name]
    first, _ = fitted(name)[0]
    again = bench.fit_elm(cfg, 0, split)[0]
    assert torch.equal(first.head_.beta, again.head_.beta)
    x_te = _test_inputs(cfg, split)
    assert np.array_equal(first.predict(x_te), again.predict(x_te))
    assert np.array_equal(first.decision_function(x_te), again.decision_function(x_te))
    other, _ = fitted(name)[1]
    assert not torch.equal(first.head_.beta, other.head_.beta)


@pytest.mark.parametrize("name", list(CONFIGS))
def test_state_dict_round_trip_reproduces_predictions(name, fitted, split):
    cfg = CONFIGS[name]
    model, _ = fitted(name)[0]
    buffer = io.BytesIO()
    torch.save({"encoder": model.encoder_.state_dict(), "head": model.head_.state_dict()}, buffer)
    buffer.seek(0)
    state = torch.load(buffer)

    encoder = cfg.make(7)  # another seed: everything must come from the state_dict
    encoder.load_state_dict(state["encoder"])
    head = LstsqHead(in_features=model.head_.in_features, out_features=model.head_.out_features)
    head.load_state_dict(state["head"])

    x_te = _test_inputs(cfg, split)
    with torch.no_grad():
        scores = head.predict(encoder.encode(x_te).double()).numpy()  # the estimator's float64 head
    assert np.array_equal(scores, model.decision_function(x_te))
    assert np.array_equal(model.classes_[scores.argmax(-1)], model.predict(x_te))


@pytest.mark.parametrize("name", list(CONFIGS))
def test_no_module_has_trainable_parameters(name, fitted):
    model, _ = fitted(name)[0]
    for module in (model.encoder_, model.head_):
        assert list(module.parameters()) == []
        assert all(not p.requires_grad for p in module.parameters())
        assert not any(b.requires_grad for b in module.buffers())


def test_bench_quick_runs_in_process_and_writes_json(tmp_path):
    out = tmp_path / "bench.json"
    before = torch.get_num_threads()
    try:
        result = bench.main(["--quick", "--out", str(out)])
    finally:
        torch.set_num_threads(before)
    saved = json.loads(out.read_text())
    assert saved["config"]["seeds"] == [0]
    assert set(saved["summary"]) == {*CONFIGS, "CNN"}
    assert saved["summary"] == json.loads(json.dumps(result["summary"]))
    assert out.with_suffix(".md").read_text().count("|") > 20
    for name in CONFIGS:
        entry = saved["summary"][name]
        assert 0.0 <= entry["test_acc_mean"] <= 1.0 and entry["fit_seconds_mean"] > 0
        assert "gcv_ridges" in entry
    assert saved["machine"]["torch"] == torch.__version__
