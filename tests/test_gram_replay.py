"""GramTrackedReplay: the Gram follows the replay's contents through evictions."""

from __future__ import annotations

import copy

import pytest
import torch
from torchrl.data import LazyMemmapStorage

from tests.objectives.test_lstsq_q import make_actor, make_data
from torchrl_elm.gram_replay import GramTrackedReplay
from torchrl_elm.objectives import LstsqQLoss


@pytest.mark.parametrize("double_dqn", [False, True])
def test_beta_from_tracked_statistics_equals_a_rebuild_through_evictions(double_dqn):
    loss = LstsqQLoss(make_actor(num_actions=3, features=24), gamma=0.9, bellman_iterations=3, double_dqn=double_dqn)
    rebuilt = copy.deepcopy(loss)
    replay = GramTrackedReplay(loss, capacity=100)
    for step in range(9):  # 9 batches of 37 into 100 slots: evictions wrap around the ring 3 times
        replay.extend(loss.cache_features_(make_data(n=37, num_actions=3, seed=step)))
        loss.solve_(replay.contents(), gram_kept=True)
        rebuilt.solve_(replay.contents())
        torch.testing.assert_close(loss.head.gram, rebuilt.head.gram, rtol=1e-10, atol=1e-10)
        torch.testing.assert_close(loss.head.beta, rebuilt.head.beta, rtol=1e-6, atol=1e-9)
    assert len(replay) == 100 and float(loss.head.total_weight) == 100.0


def test_a_batch_larger_than_the_replay_is_rejected():
    loss = LstsqQLoss(make_actor())
    with pytest.raises(ValueError, match="a batch of 11 transitions does not fit a replay of capacity 10"):
        GramTrackedReplay(loss, capacity=10).extend(loss.cache_features_(make_data(n=11)))


def test_transitions_need_cached_features():
    loss = LstsqQLoss(make_actor())
    with pytest.raises(KeyError, match="cache_features_"):
        GramTrackedReplay(loss, capacity=10).extend(make_data(n=4))


def test_gram_kept_needs_fitted_q():
    loss = LstsqQLoss(make_actor(), mode="online")
    with pytest.raises(ValueError, match="gram_kept=True needs mode='fitted_q'"):
        loss.solve_(loss.cache_features_(make_data(n=4)), gram_kept=True)


@pytest.mark.parametrize("capacity", [0, 2.5, True])
def test_capacity_must_be_a_positive_int(capacity):
    with pytest.raises(ValueError, match="capacity must be a positive int"):
        GramTrackedReplay(LstsqQLoss(make_actor()), capacity=capacity)


def test_bellman_tol_stops_the_rounds_once_beta_settles_near_the_fixed_point():
    data = make_data(n=400, num_actions=3, seed=1)
    exact = LstsqQLoss(make_actor(num_actions=3, features=24), gamma=0.5, bellman_iterations=60)
    early = LstsqQLoss(make_actor(num_actions=3, features=24), gamma=0.5, bellman_iterations=60, bellman_tol=1e-4)
    exact.solve_(exact.cache_features_(data.clone()))
    metrics = early.solve_(early.cache_features_(data.clone()))
    assert 1 < early.bellman_rounds < 60 and exact.bellman_rounds == 60
    assert metrics["bellman_rounds"] == early.bellman_rounds
    # Rounds shrink the change geometrically (float32 targets floor it near 1e-6).
    torch.testing.assert_close(early.head.beta, exact.head.beta, rtol=2e-3, atol=2e-3 * float(exact.head.beta.abs().max()))
    early.solve_(early.cache_features_(data.clone()))  # the same data again: already at its fixed point
    assert early.bellman_rounds <= 2


@pytest.mark.parametrize("tol", [0.0, 1.0, -1e-3])
def test_bellman_tol_must_lie_in_the_open_unit_interval(tol):
    with pytest.raises(ValueError, match="bellman_tol must be None or in"):
        LstsqQLoss(make_actor(), bellman_tol=tol)


def test_a_storage_of_another_size_is_rejected():
    with pytest.raises(ValueError, match="storage must be empty and hold 10 transitions, got 0 of 12"):
        GramTrackedReplay(LstsqQLoss(make_actor()), capacity=10, storage=LazyMemmapStorage(12))
