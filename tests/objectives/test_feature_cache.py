"""cache_features_: one encoder pass per observation, s′ of a step shared with s of the next."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from tests.objectives.test_lstsq_q import make_actor
from torchrl_elm.objectives import LstsqQLoss


def trajectories(num_envs=3, steps=7, obs_dim=4, done_at=((0, 2), (2, 5)), seed=0):
    """``(num_envs, steps)`` collector-style batch: s′ of step t is s of step t + 1 except after a done."""
    g = torch.Generator().manual_seed(seed)
    obs = torch.randn(num_envs, steps + 1, obs_dim, generator=g)
    nxt = obs[:, 1:].clone()
    done = torch.zeros(num_envs, steps, 1, dtype=torch.bool)
    for env, t in done_at:  # the episode ends: s′ is a terminal frame, the next s a reset frame
        done[env, t] = True
        nxt[env, t] = torch.randn(obs_dim, generator=g)
    return TensorDict({"observation": obs[:, :-1], "action": torch.zeros(num_envs, steps, 2, dtype=torch.bool),
                       "next": {"observation": nxt, "done": done, "terminated": done,
                                "reward": torch.zeros(num_envs, steps, 1)}}, batch_size=[num_envs, steps])


def encoded_rows(loss, td):
    encoder = loss.value_network.module[0].module[0]
    calls = []
    handle = encoder.register_forward_hook(lambda m, args, out: calls.append(out.get("hidden").shape[:-1].numel()))
    try:
        loss.cache_features_(td)
    finally:
        handle.remove()
    return sum(calls)


def test_features_equal_a_full_encoding_and_each_observation_is_encoded_once():
    loss = LstsqQLoss(make_actor(features=8))
    td = trajectories()
    rows = encoded_rows(loss, td)
    encoder = loss.value_network.module[0].module[0]
    torch.testing.assert_close(td["hidden"], encoder.encode(td["observation"]))
    torch.testing.assert_close(td["next", "hidden"], encoder.encode(td["next", "observation"]))
    # 21 observations s, plus s′ only where it is not the next s: 2 dones + the 3 batch ends.
    assert rows == 21 + 2 + 3


def test_features_the_policy_wrote_are_kept_and_not_recomputed():
    loss = LstsqQLoss(make_actor(features=8))
    td = trajectories()
    policy_features = torch.randn(*td.shape, 8)
    td["hidden"] = policy_features
    assert encoded_rows(loss, td) == 2 + 3
    assert torch.equal(td["hidden"], policy_features)
    assert torch.equal(td["next", "hidden"][:, :-1][~td["next", "done"][:, :-1, 0]],
                       policy_features[:, 1:][~td["next", "done"][:, :-1, 0]])


@pytest.mark.parametrize("shape", [(), (5,)])
def test_shuffled_or_single_transitions_are_encoded_in_full(shape):
    loss = LstsqQLoss(make_actor(features=8))
    td = trajectories(num_envs=1, steps=5, done_at=())[0]
    td = td[torch.randperm(5)] if shape else td[0]
    loss.cache_features_(td)
    encoder = loss.value_network.module[0].module[0]
    torch.testing.assert_close(td["next", "hidden"], encoder.encode(td["next", "observation"]))
