"""ELMRegressor / ELMClassifier: streaming equals in-memory, ridge selection, bad input, and the
scikit-learn protocol (check_estimator, clone, Pipeline, cross_val_score, GridSearchCV)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest
import torch
from sklearn.base import clone
from sklearn.datasets import load_digits
from sklearn.exceptions import DataConversionWarning, NotFittedError
from sklearn.model_selection import GridSearchCV, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.estimator_checks import parametrize_with_checks

from torchrl_elm.modules import HELMEncoder
from torchrl_elm.modules.random_features import RandomFeatures
from torchrl_elm.supervised import ELMClassifier, ELMRegressor


def encoder(d=3, seed=0):
    return RandomFeatures(in_shape=d, num_features=200, input_scale=3.0, seed=seed)


def regression_data(n=400):
    g = torch.Generator().manual_seed(0)
    x = torch.rand(n, 3, generator=g) * 2 - 1
    y = torch.stack([torch.sin(2 * x[:, 0]) + x[:, 1] ** 2, x[:, 2]], 1) + 0.01 * torch.randn(n, 2, generator=g)
    return x, y


@pytest.fixture(scope="module")
def digits():
    x, y = load_digits(return_X_y=True)
    return x / 16.0, y


@parametrize_with_checks([ELMClassifier(num_features=200), ELMRegressor(num_features=200)])
def test_sklearn_check_estimator(estimator, check):
    """Every check of scikit-learn's check_estimator passes (none needs expected_failed_checks)."""
    check(estimator)


def test_streamed_batches_equal_in_memory_fit():
    x, y = regression_data()
    in_memory = ELMRegressor(encoder(), batch_size=10_000).fit(x, y)
    batches = [(x[i : i + 37], y[i : i + 37]) for i in range(0, 400, 37)]
    streamed = ELMRegressor(encoder()).fit(batches)
    np.testing.assert_allclose(streamed.predict(x), in_memory.predict(x), rtol=1e-5, atol=1e-6)
    assert in_memory.score(x, y) > 0.99


def test_numpy_inputs_and_flat_targets_keep_their_shape():
    x, y = regression_data()
    model = ELMRegressor(encoder()).fit(x.numpy(), y[:, 0].numpy())
    assert model.predict(x.numpy()).shape == (400,)
    assert model.n_outputs_ == 1 and model.n_features_in_ == 3
    assert isinstance(model.predict(x), np.ndarray) and model.predict(x).dtype == np.float64
    assert model.score(x, y[:, 0]) > 0.98


@pytest.mark.parametrize("ridge", ["gcv", "loo"])
def test_ridge_selection_picks_a_grid_value(ridge):
    x, y = regression_data()
    model = ELMRegressor(encoder(), ridge=ridge, ridge_grid=[1e-8, 1e-4, 1.0, 1e3], batch_size=128).fit(x, y)
    assert float(model.head_.selected_ridge) in (1e-8, 1e-4)  # clean data: small ridge wins
    assert model.score(x, y) > 0.99


def test_classifier_maps_arbitrary_labels():
    g = torch.Generator().manual_seed(1)
    x = torch.randn(300, 3, generator=g)
    labels = torch.tensor([3, 7, 9])[(x[:, 0] > 0).long() + (x[:, 1] > 0).long()]
    model = ELMClassifier(encoder(), ridge=1e-4).fit(x, labels)
    assert set(model.predict(x).tolist()) <= {3, 7, 9}
    assert model.score(x, labels) > 0.95
    assert model.classes_.tolist() == [3, 7, 9]


def test_a_feature_module_encoder_is_copied_so_the_argument_stays_unfitted():
    x, y = regression_data(200)
    helm = HELMEncoder(in_shape=3, hidden_sizes=(16,), num_features=32, seed=0)
    before = {k: v.clone() for k, v in helm.state_dict().items()}
    model = ELMRegressor(helm).fit(x, y)
    assert model.encoder is helm and model.encoder_ is not helm
    assert all(torch.equal(before[k], v) for k, v in helm.state_dict().items())
    assert any(not torch.equal(before[k], v) for k, v in model.encoder_.state_dict().items())
    again = clone(model).fit(x, y)  # clone deep-copies the module argument
    assert again.encoder is not helm
    np.testing.assert_array_equal(again.predict(x), model.predict(x))


def test_random_state_seeds_the_default_encoder(digits):
    x, y = digits
    a, b, c = (ELMClassifier(num_features=64, random_state=s).fit(x, y) for s in (5, 5, 6))
    np.testing.assert_array_equal(a.decision_function(x), b.decision_function(x))
    assert not np.array_equal(a.decision_function(x), c.decision_function(x))
    assert a.encoder_.in_shape == (64,) and a.encoder_.num_features == 64 and a.n_features_in_ == 64


def test_clone_gives_an_unfitted_copy_with_the_same_parameters(digits):
    x, y = digits
    model = ELMClassifier(num_features=300, ridge=1e-2, random_state=0).fit(x, y)
    copy = clone(model)
    assert copy.get_params() == model.get_params()
    assert not hasattr(copy, "head_")
    with pytest.raises(NotFittedError, match="not fitted"):
        copy.predict(x)
    np.testing.assert_array_equal(copy.fit(x, y).predict(x), model.predict(x))


def test_pipeline_with_standard_scaler_and_cross_val_score(digits):
    x, y = digits
    pipe = make_pipeline(StandardScaler(), ELMClassifier(num_features=500, ridge=1e-2, random_state=0))
    scores = cross_val_score(pipe, x, y, cv=3)
    assert scores.shape == (3,) and scores.mean() > 0.93, scores


def test_grid_search_prefers_more_features(digits):
    x, y = digits
    search = GridSearchCV(ELMClassifier(random_state=0), {"num_features": [8, 400], "ridge": [1e-3, 1e-1]}, cv=3)
    search.fit(x, y)
    assert search.best_params_["num_features"] == 400
    assert search.best_score_ > 0.9
    assert search.best_estimator_.encoder_.num_features == 400


def test_string_labels_give_the_same_predictions_as_integer_labels(digits):
    x, y = digits
    names = np.array(["zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine"])
    by_int = ELMClassifier(num_features=200, random_state=0).fit(x, y)
    by_name = ELMClassifier(num_features=200, random_state=0).fit(x, names[y])
    assert by_name.classes_.tolist() == sorted(names.tolist())
    np.testing.assert_array_equal(by_name.predict(x), names[by_int.predict(x)])
    assert by_name.score(x, names[y]) == by_int.score(x, y)


def test_predict_proba_is_the_softmax_of_the_scores(digits):
    x, y = digits
    model = ELMClassifier(num_features=200, random_state=0).fit(x, y)
    proba = model.predict_proba(x)
    assert proba.shape == (len(x), 10) and (proba > 0).all()
    np.testing.assert_allclose(proba.sum(1), 1.0, rtol=1e-12)
    np.testing.assert_array_equal(model.classes_[proba.argmax(1)], model.predict(x))
    np.testing.assert_allclose(np.log(proba), model.predict_log_proba(x), atol=1e-12)
    scores = model.decision_function(x)
    np.testing.assert_allclose(proba, np.exp(scores) / np.exp(scores).sum(1, keepdims=True), rtol=1e-12)
    binary = ELMClassifier(num_features=200, random_state=0).fit(x, y > 4)
    np.testing.assert_allclose(binary.predict_proba(x)[:, 1], 1 / (1 + np.exp(-binary.decision_function(x))))


def test_column_vector_labels_warn_and_are_raveled(digits):
    x, y = digits
    with pytest.warns(DataConversionWarning, match="column-vector y"):
        model = ELMClassifier(num_features=32, random_state=0).fit(x, y[:, None])
    assert model.predict(x).shape == (len(x),)


def test_bad_input():
    x, y = regression_data(20)
    with pytest.raises(NotFittedError, match="not fitted"):
        ELMRegressor(encoder()).predict(x)
    with pytest.raises(ValueError, match="same number of rows"):
        ELMRegressor(encoder()).fit(x, y[:5])
    with pytest.raises(ValueError, match="requires y to be passed"):
        ELMRegressor(encoder()).fit(x)
    with pytest.raises(TypeError, match="re-iterable"):
        ELMRegressor(encoder()).fit(b for b in [(x, y)])
    with pytest.raises(TypeError, match="FeatureModule, got Linear"):
        ELMRegressor(torch.nn.Linear(3, 3)).fit(x, y)
    with pytest.raises(ValueError, match="ridge must be a finite positive number, got 0.0"):
        ELMRegressor(encoder(), ridge=0.0).fit(x, y)
    with pytest.raises(ValueError, match="activation must be one of .* got 'swish'"):
        ELMRegressor(activation="swish").fit(x, y)
    with pytest.raises(TypeError, match="random_state must be .* got str 'zero'"):
        ELMRegressor(random_state="zero").fit(x, y)
    with pytest.raises(ValueError, match="X has 2 features, but the encoder is expecting 3"):
        ELMRegressor(encoder()).fit(x[:, :2], y)
    with pytest.raises(ValueError, match="X contains NaN or inf"):
        ELMRegressor(encoder()).fit(torch.full((20, 3), float("nan")), y)
    with pytest.raises(ValueError, match="Unknown label type: continuous"):
        ELMClassifier(encoder()).fit(x, y[:, 0])
    with pytest.raises(ValueError, match="at least 2 classes .* got 1 class"):
        ELMClassifier(encoder()).fit(x, torch.zeros(20, dtype=torch.long))
    with pytest.raises(ValueError, match="could not convert string to float"):
        ELMRegressor(encoder()).fit([["a", "b", "c"]], np.zeros(1))


def test_without_scikit_learn_the_estimators_still_fit_predict_and_score():
    script = textwrap.dedent(
        """
        import sys
        sys.modules["sklearn"] = None  # import sklearn now raises ImportError
        import numpy as np
        from torchrl_elm.supervised import ELMClassifier, ELMRegressor, NotFittedError
        x = np.random.default_rng(0).normal(size=(200, 2))
        labels = np.where(x[:, 0] > 0, "right", "left")
        clf = ELMClassifier(num_features=64, random_state=0).fit(x, labels)
        reg = ELMRegressor(num_features=64, random_state=0).fit(x, x[:, 0] ** 2)
        assert not hasattr(clf, "get_params") and issubclass(NotFittedError, ValueError)
        print(clf.score(x, labels), reg.score(x, x[:, 0] ** 2), clf.predict_proba(x).sum(1).mean())
        """
    )
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    accuracy, r2, proba_sum = map(float, run.stdout.split())
    assert accuracy > 0.95 and r2 > 0.95 and proba_sum == pytest.approx(1.0)
