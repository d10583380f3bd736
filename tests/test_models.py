"""The model registry: one entry makes a model valid in the config, the CLI and the pipeline."""

from __future__ import annotations

import pytest
import torch

from torchrl_elm import models
from torchrl_elm.cli import _parser
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.modules import RandomFeatures, Standardized
from torchrl_elm.modules.conv_trunk import ConvTrunk
from torchrl_elm.modules.keypoints import SpatialSoftArgmax
from torchrl_elm.pipeline import make_agent, make_encoder, make_env


@pytest.fixture
def tiny_model():
    spec = models.register_model(models.ModelSpec("tiny", "a 16-unit random layer", RandomFeatures,
                                                  {"num_features": 16}))
    yield spec
    del models.MODELS[spec.name]


def test_a_registered_model_is_a_config_value_a_cli_choice_and_built_by_the_pipeline(tiny_model):
    cfg = load_config(env="CartPole-v1", model="tiny")
    assert _parser().parse_args(["train", "--model", "tiny"]).model == "tiny"
    agent = make_agent(cfg, make_env(cfg, seed=0))
    assert agent.encoder.out_features == 16 and agent.head.in_features == 16


def test_a_name_can_be_registered_once(tiny_model):
    with pytest.raises(ValueError, match="'tiny' is already registered"):
        models.register_model(tiny_model)


def test_an_unknown_model_gets_a_did_you_mean():
    with pytest.raises(ConfigError, match=r"model must be one of .* got 'hlem' \(did you mean 'helm'\?\)"):
        load_config(model="hlem")


def test_image_only_models_reject_vector_observations():
    cfg = load_config(env="CartPole-v1", model="lrf")
    with pytest.raises(ConfigError, match="needs image observations"):
        make_agent(cfg, make_env(cfg, seed=0))


def test_a_pre_trained_chelm_trunk_reads_raw_pixels_unless_the_config_says(tmp_path):
    trunk = tmp_path / "trunk.pt"
    ConvTrunk(in_channels=3, channels=(4,), kernel_sizes=(3,), strides=(2,)).save(trunk)
    helm = {"hidden_sizes": [8], "num_features": 16}
    for standardize, wrapped in ((None, False), (True, True)):
        cfg = load_config(env="torchrl_elm/Maze-v0", model="chelm", standardize=standardize,
                          model_kwargs={"trunk": str(trunk), "helm": helm})
        assert isinstance(make_encoder(cfg, (3, 32, 32), "pixels"), Standardized) is wrapped
    random_trunk = load_config(env="torchrl_elm/Maze-v0", model="chelm", model_kwargs={"helm": helm})
    assert isinstance(make_encoder(random_trunk, (3, 32, 32), "pixels"), Standardized)


@pytest.mark.parametrize("model,standardize,wrapped", [
    ("helm", None, True), ("kpelm", None, False), ("kpelm", True, True), ("helm", False, False)])
def test_inputs_are_standardised_by_the_models_default_unless_the_config_says(model, standardize, wrapped):
    cfg = load_config(env="torchrl_elm/Maze-v0", model=model, standardize=standardize,
                      overrides=["model_kwargs.num_features=16"])
    encoder = make_encoder(cfg, (3, 32, 32), "pixels")
    assert isinstance(encoder, Standardized) is wrapped


def test_chelm_with_a_keypoint_trunk_feeds_where_the_filters_respond_to_h_elm_on_raw_pixels():
    helm = {"hidden_sizes": [8], "num_features": 16}
    cfg = load_config(env="torchrl_elm/Maze-v0", model="chelm",
                      model_kwargs={"keypoints": {"num_maps": 4, "temperature": 0.5}, "helm": helm})
    encoder = make_encoder(cfg, (3, 32, 32), "pixels")
    assert not isinstance(encoder, Standardized)  # SpatialSoftArgmax z-scores each image itself
    assert isinstance(encoder.trunk, SpatialSoftArgmax) and encoder.trunk.temperature == 0.5
    assert encoder.helm.in_shape == (16,)  # (x, y) of 4 maps and their negatives
    assert list(encoder.parameters()) == []
    unset = load_config(env="torchrl_elm/Maze-v0", model="chelm", model_kwargs={"keypoints": None, "helm": helm})
    assert isinstance(make_encoder(unset, (3, 32, 32), "pixels"), Standardized)  # null: the random conv trunk
    frames = torch.rand(40, 3, 32, 32)
    features = encoder.fit_(frames).encode(frames)
    assert features.shape == (40, 16) and torch.isfinite(features).all()


def test_chelm_refuses_a_keypoint_trunk_beside_another_trunk():
    cfg = load_config(env="torchrl_elm/Maze-v0", model="chelm",
                      model_kwargs={"keypoints": {"num_maps": 4}, "trunk_kwargs": {"channels": [4]}})
    with pytest.raises(ConfigError, match=r"bad model_kwargs for model 'chelm': chelm takes keypoints or a trunk, not both: got keypoints=\{'num_maps': 4\}"):
        make_encoder(cfg, (3, 32, 32), "pixels")
    cfg = load_config(env="torchrl_elm/Maze-v0", model="chelm", model_kwargs={"keypoints": 16})
    with pytest.raises(ConfigError, match="chelm's keypoints must be a mapping of SpatialSoftArgmax arguments, got 16"):
        make_encoder(cfg, (3, 32, 32), "pixels")
