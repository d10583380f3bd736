"""``model: dqn``: TorchRL's DQNLoss baseline in the same loop, config, checkpoint and ``eval`` as the ELM."""

from __future__ import annotations

import pytest
import torch

from torchrl_elm.agent_io import evaluate_checkpoint, load_agent
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.learners import GradientLearner
from torchrl_elm.pipeline import DQNAgent, make_agent, make_env
from torchrl_elm.train import train

SMALL_CNN = ["model_kwargs.channels=[8]", "model_kwargs.kernel_sizes=[3]", "model_kwargs.strides=[2]",
             "model_kwargs.hidden=[32]"]
COLOUR_SORTING = ["env_kwargs.n_classes=2", "env_kwargs.sort_by=color", "image_size=16", "gamma=0.0",
                  "init_random_frames=200", "frames_per_batch=100", "updates_per_batch=20", "lr=0.001",
                  "eps_frames=1000", "eval_first=250", "eval_interval=1000", "threshold=8.0", "progress=false",
                  "logger=csv", *SMALL_CNN]


def test_dqn_learns_to_sort_two_colours_from_pixels(tmp_path):
    """A random policy puts half the objects in the right bin (return ~5 of 10); DQN's CNN learns the rule."""
    cfg = load_config(env="torchrl_elm/ObjectSorting-v0", model="dqn", frames=3000, stop_on_solve=True,
                      out=str(tmp_path / "run"), overrides=COLOUR_SORTING)
    summary = train(cfg)
    assert summary["model"] == "dqn" and summary["solve_frames"] is not None
    assert summary["eval_return_mean"] >= 8.0  # the held-out final evaluation, not the one that stopped the run
    assert summary["seconds"]["gradient_steps"] > 0 and "solve" not in summary["seconds"]
    replayed = evaluate_checkpoint(tmp_path / "run")  # the checkpoint holds the trained network
    assert replayed["return_mean"] == pytest.approx(summary["eval_return_mean"])


def test_the_geometric_schedule_evaluates_from_the_first_batch_boundary(tmp_path):
    cfg = load_config(env="torchrl_elm/ObjectSorting-v0", model="dqn", frames=2200, out=str(tmp_path / "run"),
                      overrides=[*COLOUR_SORTING, "eval_episodes=1", "updates_per_batch=1", "threshold=100"])
    train(cfg)
    rows = (tmp_path / "run" / "logs" / "run" / "scalars" / "eval" / "return_mean.csv").read_text().split()
    assert [int(row.split(",")[0]) for row in rows] == [300, 500, 1000, 2000, 2200]  # 250 falls at 300


def test_the_network_is_a_cnn_for_images_and_an_mlp_for_vectors():
    image = load_config(env="torchrl_elm/ObjectSorting-v0", model="dqn", overrides=["image_size=16", *SMALL_CNN])
    agent = make_agent(image, make_env(image, seed=0))
    assert isinstance(agent, DQNAgent) and agent.network.trunk is not None
    assert agent.network.trunk.config["channels"] == [8]
    vector = load_config(env="CartPole-v1", model="dqn", model_kwargs={"hidden": [24, 12]})
    agent = make_agent(vector, make_env(vector, seed=0))
    widths = [m.out_features for m in agent.network.mlp if isinstance(m, torch.nn.Linear)]
    assert agent.network.trunk is None and widths == [24, 12, 2]


def test_a_hard_target_update_copies_the_network_every_interval():
    cfg = load_config(env="CartPole-v1", model="dqn", batch_size=8, updates_per_batch=1, target_update_interval=3,
                      model_kwargs={"hidden": [8]})
    env = make_env(cfg, seed=0)
    learner = GradientLearner(cfg, env)
    learner.warm_up(env.rollout(40))
    loss = learner.agent.loss

    def synced() -> bool:
        online = loss.value_network_params.flatten_keys()
        target = loss.target_value_network_params.flatten_keys()
        return all(torch.equal(online[k], target[k]) for k in online.keys())

    pattern = []
    for _ in range(7):
        learner.update()
        pattern.append(synced())
    assert pattern == [False, False, True, False, False, True, False]  # every 3rd gradient step


@pytest.mark.parametrize("override, message", [
    ("lr=0", "lr must be > 0, got 0.0"),
    ("target_tau=1.5", "target_tau must be in (0, 1], got 1.5"),
    ("max_grad_norm=-1", "max_grad_norm must be > 0 or None, got -1.0"),
    ("updates_per_batch=0", "updates_per_batch must be >= 1, got 0"),
    ("td_loss=huber", "td_loss must be one of ['l2', 'smooth_l1'], got 'huber'"),
    ("eval_first=0", "eval_first must be >= 1 or None, got 0"),
])
def test_bad_dqn_settings_are_rejected_by_name(override, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")):
        load_config(model="dqn", overrides=[override])


def test_an_elm_model_kwarg_on_dqn_names_the_model(tmp_path):
    cfg = load_config(env="CartPole-v1", model="dqn", model_kwargs={"num_features": 64}, out=str(tmp_path / "r"))
    with pytest.raises(ConfigError, match="bad model_kwargs for model 'dqn'.*num_features"):
        train(cfg)
    assert not (tmp_path / "r").exists()


def test_a_dqn_checkpoint_loads_as_a_dqn_agent(tmp_path):
    cfg = load_config(env="CartPole-v1", model="dqn", frames=300, out=str(tmp_path / "run"),
                      overrides=["init_random_frames=100", "frames_per_batch=100", "updates_per_batch=2",
                                 "batch_size=16", "eval_interval=100", "eval_episodes=2", "progress=false",
                                 "model_kwargs.hidden=[8]"])
    train(cfg)
    loaded_cfg, agent = load_agent(tmp_path / "run")
    assert loaded_cfg.model == "dqn" and isinstance(agent, DQNAgent)
    assert agent.exploration.eps < cfg.eps_start  # ε was saved with the weights


def _tiny_maze(model: str, out, *extra: str):
    return load_config(env="torchrl_elm/Maze-v0", model=model, out=str(out), frames=200, overrides=[
        "env_kwargs.size=5", "image_size=16", "init_random_frames=100", "encoder_fit_frames=100",
        "frames_per_batch=100", "eval_interval=100", "eval_episodes=2", "progress=false", "logger=none", *extra])


def test_chelm_takes_its_frozen_trunk_from_a_dqn_run(tmp_path):
    train(_tiny_maze("dqn", tmp_path / "dqn", *SMALL_CNN, "updates_per_batch=2", "batch_size=8"))
    dqn = load_agent(tmp_path / "dqn")[1].network.trunk
    helm = ["model_kwargs.helm.hidden_sizes=[8]", "model_kwargs.helm.num_features=16"]
    cfg = _tiny_maze("chelm", tmp_path / "chelm", f"model_kwargs.trunk={tmp_path / 'dqn'}", "standardize=false", *helm)
    train(cfg)
    chelm = load_agent(tmp_path / "chelm")[1].encoder.trunk
    assert [t.shape for t in chelm.state_dict().values()] == [t.shape for t in dqn.state_dict().values()]
    assert all(torch.equal(a, b) for a, b in zip(chelm.state_dict().values(), dqn.state_dict().values(), strict=True))


def test_a_dqn_trunk_of_another_image_size_or_model_is_refused(tmp_path):
    train(_tiny_maze("dqn", tmp_path / "dqn", *SMALL_CNN, "updates_per_batch=2", "batch_size=8"))
    trunk = f"model_kwargs.trunk={tmp_path / 'dqn'}"
    with pytest.raises(ValueError, match=r"observed images of shape \(3, 16, 16\), this run \(3, 24, 24\)"):
        train(_tiny_maze("chelm", tmp_path / "a", trunk, "standardize=false", "image_size=24"))
    with pytest.raises(ConfigError, match="set standardize: false"):
        train(_tiny_maze("chelm", tmp_path / "b", trunk, "standardize=true"))
    train(_tiny_maze("elm", tmp_path / "elm", "model_kwargs.num_features=8"))
    with pytest.raises(ValueError, match="is a 'elm' run; a trunk comes from a 'dqn' run"):
        train(_tiny_maze("chelm", tmp_path / "c", f"model_kwargs.trunk={tmp_path / 'elm'}", "standardize=false"))
