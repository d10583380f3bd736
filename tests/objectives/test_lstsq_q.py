"""LstsqQLoss in TorchRL's loss-test style, plus convergence to a known Q*."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import OneHot
from torchrl.modules import QValueActor
from torchrl.objectives import ValueEstimators

from torchrl_elm.modules import LstsqHead, RandomFeatures
from torchrl_elm.objectives import LstsqQLoss
from torchrl_elm.solvers import KernelRidgeFactor, RidgeFactor


def make_actor(num_actions=2, obs_dim=4, features=16, **head_kwargs):
    encoder = RandomFeatures(in_shape=obs_dim, num_features=features, seed=0)
    head = LstsqHead(in_features=features, out_features=num_actions, per_output=True, **head_kwargs)
    return QValueActor(TensorDictSequential(encoder, head), spec=OneHot(num_actions))


def make_data(n=64, obs_dim=4, num_actions=2, seed=0, reward_key="reward"):
    g = torch.Generator().manual_seed(seed)
    action = torch.randint(0, num_actions, (n,), generator=g)
    return TensorDict(
        {
            "observation": torch.randn(n, obs_dim, generator=g),
            "action": nn.functional.one_hot(action, num_actions).bool(),
            "next": {
                "observation": torch.randn(n, obs_dim, generator=g),
                reward_key: torch.randn(n, 1, generator=g),
                "done": torch.rand(n, 1, generator=g) < 0.2,
                "terminated": torch.rand(n, 1, generator=g) < 0.1,
            },
        },
        batch_size=[n],
    )


def test_forward_is_pure_and_returns_loss_metrics():
    loss = LstsqQLoss(make_actor(), gamma=0.9)
    data = make_data()
    loss.solve_(data)
    before_data = data.clone()
    before_state = {k: v.clone() for k, v in loss.state_dict().items()}
    out = loss(data)
    assert set(out.keys()) == {"loss_td", "td_error_rmse", "q_mean", "target_mean"}
    assert (data == before_data).all()
    assert set(data.keys(True, True)) == set(before_data.keys(True, True))
    for k, v in loss.state_dict().items():
        torch.testing.assert_close(v, before_state[k], rtol=0, atol=0, equal_nan=True, msg=k)
    torch.testing.assert_close(out["td_error_rmse"] ** 2, out["loss_td"])


def test_solve_reduces_the_td_error_of_its_data():
    loss = LstsqQLoss(make_actor(features=64), gamma=0.0, bellman_iterations=1)
    data = make_data(n=256)
    before = loss(data)["loss_td"]
    after = loss.solve_(data)["loss_td"]
    assert after < 0.8 * before


def test_cached_features_give_the_same_solve_without_the_observations():
    fresh, cached = LstsqQLoss(make_actor(), gamma=0.9), LstsqQLoss(make_actor(), gamma=0.9)
    data = make_data(n=300)
    stored = cached.cache_features_(data.clone()).exclude("observation", ("next", "observation"))
    assert stored["hidden"].shape == stored["next", "hidden"].shape == (300, 16)
    fresh.solve_(data)
    cached.solve_(stored)  # would fail without the observations if features were recomputed
    torch.testing.assert_close(cached.head.beta, fresh.head.beta)
    torch.testing.assert_close(cached(stored)["loss_td"], fresh(data)["loss_td"])


def test_partial_cache_is_ignored_and_features_recomputed():
    loss = LstsqQLoss(make_actor(), gamma=0.9)
    data = make_data()
    data["hidden"] = torch.zeros(64, 16)  # e.g. what a collector's policy wrote; no ("next", "hidden")
    reference = LstsqQLoss(make_actor(), gamma=0.9)
    loss.solve_(data)
    reference.solve_(data.exclude("hidden"))
    torch.testing.assert_close(loss.head.beta, reference.head.beta)


@pytest.mark.parametrize("when", ["before", "after"])
def test_set_keys_before_and_after_make_value_estimator(when):
    loss = LstsqQLoss(make_actor(), gamma=0.0, bellman_iterations=1)
    if when == "after":
        loss.make_value_estimator(ValueEstimators.TD0, gamma=0.0)
    loss.set_keys(reward="rew")
    if when == "before":
        loss.make_value_estimator(gamma=0.0)
    assert loss.value_estimator.tensor_keys.reward == "rew"
    data = make_data(reward_key="rew")
    loss.solve_(data)
    # γ = 0: the targets are the rewards themselves.
    torch.testing.assert_close(loss(data)["target_mean"], data["next", "rew"].mean())


def test_only_td0_is_supported():
    with pytest.raises(ValueError, match="TD\\(0\\) targets only"):
        LstsqQLoss(make_actor()).make_value_estimator(ValueEstimators.TD1)


def test_target_head_is_isolated_and_synced_on_schedule():
    loss = LstsqQLoss(make_actor(), mode="online", target_update_interval=2, gamma=0.5)
    data = make_data()
    loss.solve_(data)
    assert torch.equal(loss.target_beta, torch.zeros_like(loss.target_beta))
    assert not torch.equal(loss.head.beta, loss.target_beta)
    loss.solve_(data)
    assert torch.equal(loss.target_beta, loss.head.beta)
    loss.head.beta.add_(1.0)  # the target is a copy, not a view
    assert not torch.equal(loss.target_beta, loss.head.beta)


def test_truncation_bootstraps_and_termination_masks():
    loss = LstsqQLoss(make_actor(), gamma=0.5, bellman_iterations=1)
    loss.target_beta.fill_(1.0)  # Q_target = Σφ + 1 for every action
    data = make_data(n=3)
    data["next", "done"] = torch.tensor([[False], [True], [True]])
    data["next", "terminated"] = torch.tensor([[False], [False], [True]])
    chunk = loss._prepare_chunk(data)
    v_next = loss.head.predict(chunk.next_features, beta=loss.target_beta).max(-1).values
    expected = data["next", "reward"][:, 0] + 0.5 * v_next * torch.tensor([1.0, 1.0, 0.0])
    torch.testing.assert_close(loss._targets(chunk), expected)


def test_double_dqn_evaluates_the_target_at_the_online_argmax():
    loss = LstsqQLoss(make_actor(), gamma=1.0, double_dqn=True)
    loss.head.beta.copy_(torch.randn_like(loss.head.beta))
    loss.target_beta.copy_(torch.randn_like(loss.target_beta))
    data = make_data(n=8)
    data["next", "terminated"].zero_()
    chunk = loss._prepare_chunk(data)
    greedy = loss.head.predict(chunk.next_features).argmax(-1, keepdim=True)
    q_tgt = loss.head.predict(chunk.next_features, beta=loss.target_beta).gather(-1, greedy)[:, 0]
    torch.testing.assert_close(loss._targets(chunk), data["next", "reward"][:, 0] + q_tgt)


def test_state_dict_round_trip():
    loss = LstsqQLoss(make_actor(), gamma=0.9)
    data = make_data()
    loss.solve_(data)
    fresh = LstsqQLoss(make_actor(), gamma=0.9)
    fresh.load_state_dict(loss.state_dict())
    assert torch.equal(fresh.target_beta, loss.target_beta)
    assert (fresh(data) == loss(data)).all()


def chain_mdp(n_states=5, gamma=0.9):
    """Deterministic chain: action 1 moves right, 0 moves left; reward 1 on entering the last state
    (terminal). Returns all (s, a) transitions with one-hot observations and the exact Q*."""
    obs, act, nxt, rew, term = [], [], [], [], []
    for s in range(n_states - 1):
        for a in (0, 1):
            s2 = min(s + 1, n_states - 1) if a == 1 else max(s - 1, 0)
            obs.append(s), act.append(a), nxt.append(s2)
            rew.append(1.0 if s2 == n_states - 1 else 0.0), term.append(s2 == n_states - 1)
    eye = torch.eye(n_states)
    data = TensorDict(
        {
            "observation": eye[obs],
            "action": nn.functional.one_hot(torch.tensor(act), 2).bool(),
            "next": {
                "observation": eye[nxt],
                "reward": torch.tensor(rew)[:, None],
                "done": torch.tensor(term)[:, None],
                "terminated": torch.tensor(term)[:, None],
            },
        },
        batch_size=[len(obs)],
    )
    # Q*(s, right) = γ^(steps to goal − 1), Q*(s, left) = γ·V*(s − 1 or s).
    v = torch.tensor([gamma ** (n_states - 2 - s) for s in range(n_states - 1)])
    q_right = v
    q_left = gamma * v[torch.clamp(torch.arange(n_states - 1) - 1, min=0)]
    return data, torch.stack([q_left, q_right], 1), eye[: n_states - 1]


@pytest.mark.parametrize("mode", ["fitted_q", "online"])
def test_solved_head_reaches_q_star_on_a_chain(mode):
    data, q_star, states = chain_mdp()
    identity = TensorDictModule(nn.Identity(), in_keys=["observation"], out_keys=["hidden"])
    head = LstsqHead(in_features=5, out_features=2, per_output=True, bias=False, ridge=1e-8)
    actor = QValueActor(TensorDictSequential(identity, head), spec=OneHot(2))
    # Online mode must forget targets of stale target heads: decay < 1.
    loss = LstsqQLoss(actor, gamma=0.9, mode=mode, bellman_iterations=60, decay=0.3)
    for _ in range(1 if mode == "fitted_q" else 80):
        loss.solve_(data)
    q = head.predict(states)
    torch.testing.assert_close(q, q_star, atol=1e-3, rtol=0)


@pytest.mark.parametrize("alpha", [0.5, 0.8])
def test_advantage_learning_keeps_the_values_of_best_actions_and_widens_every_gap(alpha):
    """Its fixed point: Q(s, a) = V*(s) − (V*(s) − Q*(s, a)) / (1 − α) — the gaps grow by 1 / (1 − α)."""
    data, q_star, states = chain_mdp()
    identity = TensorDictModule(nn.Identity(), in_keys=["observation"], out_keys=["hidden"])
    head = LstsqHead(in_features=5, out_features=2, per_output=True, bias=False, ridge=1e-8)
    loss = LstsqQLoss(QValueActor(TensorDictSequential(identity, head), spec=OneHot(2)), gamma=0.9,
                      advantage_learning=alpha, bellman_iterations=300)
    loss.solve_(data)
    v_star = q_star.max(-1, keepdim=True).values
    torch.testing.assert_close(head.predict(states), v_star - (v_star - q_star) / (1 - alpha), atol=1e-3, rtol=0)


def test_bad_arguments_and_data():
    with pytest.raises(ValueError, match="exactly one LstsqHead"):
        LstsqQLoss(QValueActor(nn.Linear(4, 2), spec=OneHot(2)))
    shared = LstsqHead(in_features=4, out_features=2)
    with pytest.raises(ValueError, match="per_output=True"):
        LstsqQLoss(QValueActor(TensorDictSequential(
            TensorDictModule(nn.Identity(), in_keys=["observation"], out_keys=["hidden"]), shared), spec=OneHot(2)))
    for kwargs, match in [({"mode": "batch"}, "mode must be"), ({"gamma": 1.5}, "gamma must be"),
                          ({"decay": 0.0}, "decay must be"), ({"bellman_iterations": 0}, "bellman_iterations"),
                          ({"advantage_learning": 1.0}, r"advantage_learning must be in \[0, 1\)")]:
        with pytest.raises(ValueError, match=match):
            LstsqQLoss(make_actor(), **kwargs)
    loss = LstsqQLoss(make_actor())
    with pytest.raises(KeyError, match="lacks the key"):
        loss.solve_(make_data().exclude("action"))
    with pytest.raises(TypeError, match="TensorDicts"):
        loss.solve_([torch.zeros(3)])
    with pytest.raises(ValueError, match="no transitions"):
        loss.solve_([])


def test_tied_one_hot_actions_count_as_the_first_hot_entry_like_the_env():
    loss = LstsqQLoss(make_actor(num_actions=3), gamma=0.0, bellman_iterations=1)
    data = make_data(n=4, num_actions=3)
    data["action"] = torch.tensor([[1, 1, 0], [0, 1, 1], [0, 0, 1], [1, 0, 0]]).bool()
    assert loss._prepare_chunk(data).action.tolist() == [0, 1, 2, 0]


def test_few_rows_per_action_solve_through_the_kernel_form_to_the_same_beta():
    data = make_data(n=40, num_actions=3)
    kernel, gram = (LstsqQLoss(make_actor(num_actions=3, features=64, kernel_rows=rows), gamma=0.9,
                               bellman_iterations=3) for rows in (None, 0))
    for loss in (kernel, gram):
        loss.solve_(data)
    assert isinstance(kernel.head._factor[1], KernelRidgeFactor)  # ≤ 32 rows per action of 65 columns
    assert isinstance(gram.head._factor[1], RidgeFactor)
    torch.testing.assert_close(kernel.head.beta, gram.head.beta, rtol=1e-9, atol=1e-10)
    torch.testing.assert_close(kernel.target_beta, gram.target_beta, rtol=1e-9, atol=1e-10)
