"""``n_steps``: n-step returns for both learners, checked against returns summed by hand."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictSequential
from torchrl.data import OneHot
from torchrl.modules import QValueActor

from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.learners import ClosedFormLearner, GradientLearner
from torchrl_elm.modules import LstsqHead, RandomFeatures
from torchrl_elm.n_step import NStepReturns
from torchrl_elm.objectives import LstsqQLoss
from torchrl_elm.pipeline import make_env
from torchrl_elm.train import train


def _batch(envs: int, steps: int, seed: int = 0) -> TensorDict:
    """``envs`` × ``steps`` of a fake trajectory with terminations and truncations scattered in it."""
    g = torch.Generator().manual_seed(seed)
    obs = torch.randn(envs, steps + 1, 3, generator=g)
    terminated = torch.rand(envs, steps, 1, generator=g) < 0.15
    truncated = ~terminated & (torch.rand(envs, steps, 1, generator=g) < 0.1)
    return TensorDict({
        "observation": obs[:, :-1],
        "action": torch.nn.functional.one_hot(torch.randint(0, 2, (envs, steps), generator=g), 2).bool(),
        "next": {"observation": obs[:, 1:], "reward": torch.randn(envs, steps, 1, generator=g),
                 "terminated": terminated, "truncated": truncated, "done": terminated | truncated},
    }, batch_size=[envs, steps])


def _by_hand(batch: TensorDict, gamma: float, n: int) -> dict[str, torch.Tensor]:
    """The n-step transition of every step, by loops: the window stops at its episode's or batch's end."""
    envs, steps = batch.shape
    out = {key: torch.zeros(envs, steps) for key in ("reward", "steps", "terminated", "done")}
    out["next_observation"] = torch.zeros(envs, steps, *batch["next", "observation"].shape[2:])
    for b in range(envs):
        for t in range(steps):
            ret, m = 0.0, 0
            while m < n and t + m < steps:
                ret += gamma**m * float(batch["next", "reward"][b, t + m])
                m += 1
                if batch["next", "done"][b, t + m - 1]:
                    break
            out["reward"][b, t], out["steps"][b, t] = ret, m
            out["terminated"][b, t] = float(batch["next", "terminated"][b, t + m - 1])
            out["done"][b, t] = float(batch["next", "done"][b, t + m - 1])
            out["next_observation"][b, t] = batch["next", "observation"][b, t + m - 1]
    return out


@pytest.mark.parametrize("n", [2, 3, 5])
def test_every_step_sums_its_window_and_bootstraps_from_its_end(n):
    batch = _batch(envs=3, steps=20)
    assert batch["next", "terminated"].any() and batch["next", "truncated"].any()
    out = NStepReturns(gamma=0.9, n_steps=n)(batch)
    expected = _by_hand(batch, 0.9, n)
    torch.testing.assert_close(out["next", "reward"][..., 0], expected["reward"])
    torch.testing.assert_close(out["steps_to_next_obs"].float(), expected["steps"])
    torch.testing.assert_close(out["next", "terminated"][..., 0].float(), expected["terminated"])
    torch.testing.assert_close(out["next", "done"][..., 0].float(), expected["done"])
    torch.testing.assert_close(out["next", "observation"], expected["next_observation"])
    torch.testing.assert_close(out["next", "original_reward"], batch["next", "reward"])
    assert torch.equal(batch["next", "reward"], _batch(envs=3, steps=20)["next", "reward"])  # input untouched


def test_one_step_leaves_the_batch_as_it_is():
    batch = _batch(envs=2, steps=6)
    assert NStepReturns(gamma=0.9, n_steps=1)(batch) is batch


def test_a_single_env_batch_has_no_env_dim():
    batch = _batch(envs=1, steps=12)
    flat = NStepReturns(gamma=0.8, n_steps=3)(batch[0])
    torch.testing.assert_close(flat["next", "reward"][..., 0], _by_hand(batch, 0.8, 3)["reward"][0])


@pytest.mark.parametrize("n_steps, gamma", [(0, 0.9), (True, 0.9), (2, 0.0)])
def test_bad_windows_are_refused(n_steps, gamma):
    with pytest.raises(ValueError, match="n_steps must be a positive int|need gamma in"):
        NStepReturns(gamma=gamma, n_steps=n_steps)


def test_the_closed_form_targets_discount_the_bootstrap_by_gamma_to_the_window():
    net = QValueActor(TensorDictSequential(RandomFeatures(in_shape=3, num_features=16, seed=0),
                                           LstsqHead(in_features=16, out_features=2, per_output=True)), spec=OneHot(2))
    loss = LstsqQLoss(net, gamma=0.9)
    batch = _batch(envs=2, steps=30)
    loss.solve_(batch.reshape(-1))  # some β, copied to the target head
    out = NStepReturns(gamma=0.9, n_steps=4)(batch).reshape(-1)
    with torch.no_grad():
        q_next = net(out["next"].clone())["action_value"].max(-1).values
    expected = (out["next", "reward"][:, 0]
                + 0.9 ** out["steps_to_next_obs"].float() * (~out["next", "terminated"][:, 0]) * q_next)
    assert float(loss(out)["target_mean"]) == pytest.approx(float(expected.mean()), rel=1e-5)


@pytest.mark.parametrize("model", ["elm", "dqn"])
def test_a_learner_stores_n_step_transitions_and_returns_the_one_step_ones(model):
    cfg = load_config(env="CartPole-v1", model=model, n_steps=3, model_kwargs={"num_features": 8} if model == "elm"
                      else {"hidden": [8]}, batch_size=8)
    env = make_env(cfg, seed=0)
    learner = (ClosedFormLearner if model == "elm" else GradientLearner)(cfg, env)
    rollout = env.rollout(60, break_when_any_done=False)
    flat = learner.warm_up(rollout)
    assert torch.equal(flat["next", "reward"], rollout["next", "reward"].reshape(-1, 1))  # for the episode logs
    stored = learner.buffer[:]
    expected = _by_hand(rollout.unsqueeze(0), cfg.gamma, 3)
    torch.testing.assert_close(stored["next", "reward"][:, 0], expected["reward"][0])
    torch.testing.assert_close(stored["steps_to_next_obs"].float(), expected["steps"][0])
    window_end = expected["steps"][0].long() - 1 + torch.arange(60)
    if model == "elm":  # the features of s_{t+m}, as the encoder computes them
        features = learner.agent.loss._encode(rollout["next"][window_end])
        torch.testing.assert_close(stored["next", learner.agent.loss.features_key], features)
    else:
        torch.testing.assert_close(stored["next", "observation"], rollout["next", "observation"][window_end])


@pytest.mark.parametrize("model", ["elm", "dqn"])
def test_a_run_with_n_step_targets_logs_the_same_warm_up_episodes(model, tmp_path):
    """Episode returns are the env's one-step rewards summed, whatever the targets."""
    def run(n, out):
        kwargs = {"num_features": 16} if model == "elm" else {"hidden": [16]}
        cfg = load_config(env="CartPole-v1", model=model, n_steps=n, frames=400, frames_per_batch=100,
                          init_random_frames=200, encoder_fit_frames=200, eval_interval=200, eval_episodes=2,
                          progress=False, model_kwargs=kwargs, updates_per_batch=2, out=str(out))
        summary = train(cfg)
        rows = (out / "logs" / out.name / "scalars" / "train" / "episode_return.csv").read_text().split()
        return summary, [tuple(map(float, row.split(","))) for row in rows]

    one, one_rows = run(1, tmp_path / "n1")
    three, three_rows = run(3, tmp_path / "n3")
    warm_up = [row for row in one_rows if row[0] <= 200]
    assert warm_up and [row for row in three_rows if row[0] <= 200] == warm_up
    assert three["frames"] == one["frames"] == 400
    assert three["final_td_error_rmse"] != one["final_td_error_rmse"]  # the targets did change


@pytest.mark.parametrize("overrides, message", [
    (["n_steps=0"], "n_steps must be >= 1, got 0"),
    (["n_steps=11", "frames_per_batch=40", "num_envs=4"],
     "n_steps=11 must be <= the steps each env takes per batch (frames_per_batch / 4 = 10)"),
    (["n_steps=3", "gamma=0"], "n_steps=3 needs gamma > 0"),
])
def test_bad_n_steps_are_named(overrides, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_config(env="CartPole-v1", overrides=overrides)
