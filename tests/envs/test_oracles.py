"""Exact oracles: success of the oracle policy, Bellman consistency, BFS cross-checks."""

from __future__ import annotations

import itertools
from collections import deque

import gymnasium as gym
import numpy as np
import pytest

from envs.slide_puzzle import exact_distances, limited_distances
from envs.target_reach import TargetReachEnv
from tests.envs.helpers import ENV_IDS, make

SETTINGS = [(env_id, {}) for env_id in ENV_IDS] + [
    ("torchrl_elm/TargetReach-v0", {"links": 3, "joint_steps": 36, "success_radius": 0.05}),
    ("torchrl_elm/Maze-v0", {"size": 15, "new_maze_each_episode": True, "max_episode_steps": 450}),
    ("torchrl_elm/Maze-v0", {"size": 6, "random_goal": True}),
    ("torchrl_elm/SlidePuzzle-v0", {"rows": 4, "cols": 4, "scramble_depth": 8}),
    ("torchrl_elm/SlidePuzzle-v0", {"rows": 2, "cols": 2, "scramble_depth": 12}),
    ("torchrl_elm/ObjectSorting-v0", {"sort_by": "color", "n_classes": 6}),
    ("torchrl_elm/RockPaperScissors-v0", {"opponent": "patterned"}),
    ("torchrl_elm/RockPaperScissors-v0", {"opponent": "biased"}),
]
IDS = [f"{env_id.split('/')[1]}-{i}" for i, (env_id, _) in enumerate(SETTINGS)]


@pytest.mark.parametrize(("env_id", "kwargs"), SETTINGS, ids=IDS)
def test_oracle_policy_always_succeeds(env_id, kwargs):
    env = make(env_id, **kwargs)
    for episode in range(10):
        env.reset(seed=episode)
        while True:
            action = env.unwrapped.optimal_actions()[0]
            _, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        assert terminated and info["is_success"], (env_id, kwargs, episode)


def _bellman_check(env, gamma: float, steps: int) -> None:
    """Q*(s, a) == r + gamma * (1 - terminated) * max Q*(s') for every action along a rollout.

    Every env's reward is deterministic given the state except RPS with reveal="previous"
    against an i.i.d. opponent, which is tested separately; the next object / gesture is random
    but V* does not depend on it, so one sample per action is exact.
    """
    base = env.unwrapped
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(steps):
        state = base.get_state()
        q = base.q_star(gamma)
        for action in range(base.action_space.n):
            base.set_state(state)
            _, reward, terminated, _, _ = base.step(action)
            target = reward + (0.0 if terminated else gamma * base.q_star(gamma).max())
            assert q[action] == pytest.approx(target, rel=1e-12, abs=1e-12), (state, action)
        base.set_state(state)
        optimal = base.optimal_actions()
        np.testing.assert_array_equal(np.flatnonzero(np.isclose(q, q.max())), optimal)
        _, _, terminated, _, _ = base.step(int(rng.choice(optimal)))
        if terminated:
            env.reset()


@pytest.mark.parametrize(("env_id", "kwargs"), SETTINGS[:-1], ids=IDS[:-1])
@pytest.mark.parametrize("gamma", [0.9, 0.99])
def test_q_star_satisfies_bellman(env_id, kwargs, gamma):
    _bellman_check(make(env_id, **kwargs), gamma, steps=12)


def test_q_star_expected_reward_against_biased_opponent():
    env = make("torchrl_elm/RockPaperScissors-v0", opponent="biased", reveal="previous", rounds=3)
    base = env.unwrapped
    env.reset(seed=0)
    gamma = 0.9
    probs = np.array([0.5, 0.3, 0.2])
    expected = np.array([probs[2] - probs[1], probs[0] - probs[2], probs[1] - probs[0]])
    best = expected.max()
    np.testing.assert_allclose(base.q_star(gamma), expected + gamma * (best + gamma * best))
    assert base.optimal_actions() == [1]  # paper counters the most likely rock
    # Monte Carlo: the mean reward of paper matches its expectation
    state, rewards = base.get_state(), []
    for _ in range(3000):
        base.set_state(state)
        rewards.append(base.step(1)[1])
    assert np.mean(rewards) == pytest.approx(expected[1], abs=0.05)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sample_eval_set(env_id):
    env = make(env_id)
    env.reset(seed=0)
    before = env.unwrapped.get_state()
    data = env.unwrapped.sample_eval_set(16, seed=5, gamma=0.95)
    n_actions = env.action_space.n
    assert data["observations"].shape == (16, 64, 64, 3)
    assert data["observations"].dtype == np.uint8
    assert data["q_star"].shape == (16, n_actions) and data["q_star"].dtype == np.float64
    assert data["optimal_action_mask"].shape == (16, n_actions)
    assert data["optimal_action_mask"].any(axis=1).all()
    best = data["q_star"].max(axis=1, keepdims=True)
    np.testing.assert_array_equal(data["optimal_action_mask"], np.isclose(data["q_star"], best))
    assert env.unwrapped.get_state() == before
    again = env.unwrapped.sample_eval_set(16, seed=5, gamma=0.95)
    np.testing.assert_array_equal(again["observations"], data["observations"])
    # the observation of a state is what set_state returns and what the env shows
    state = env.unwrapped.evaluation_states(1, seed=5)[0]
    np.testing.assert_array_equal(env.unwrapped.set_state(state), data["observations"][0])
    assert data["states"][0] == state and len(data["states"]) == 16  # the states those rows are of


def test_sample_eval_set_before_reset():
    env = make("torchrl_elm/Maze-v0")
    data = env.unwrapped.sample_eval_set(3, seed=0, gamma=0.9)
    assert data["q_star"].shape == (3, 4)


def _explicit_bfs(env: TargetReachEnv) -> dict:
    steps, links = env.joint_steps, env.links
    moves = [(j, sign) for j in range(links) for sign in (1, -1)]
    goals = {tuple(int(v) for v in g) for g in env.goal_configurations()}
    dist = dict.fromkeys(goals, 0)
    queue = deque(goals)
    while queue:
        config = queue.popleft()
        for joint, sign in moves:
            nxt = tuple((v + sign) % steps if i == joint else v for i, v in enumerate(config))
            if nxt not in dist:
                dist[nxt] = dist[config] + 1
                queue.append(nxt)
    return dist


@pytest.mark.parametrize("links", [2, 3])
def test_arm_closed_form_distance_equals_bfs(links):
    env = TargetReachEnv(links=links, joint_steps=12, success_radius=0.15)
    env.reset(seed=links)
    dist = _explicit_bfs(env)
    for config in itertools.islice(dist, 0, None, 7):
        env.set_state(env.get_state()._replace(joints=config))
        assert env.goal_distance() == dist[config]


def test_puzzle_bfs_tables():
    d33 = exact_distances(3, 3)
    assert (d33 >= 0).sum() == 181440 and d33.max() == 31
    d23 = exact_distances(2, 3)
    assert (d23 >= 0).sum() == 360 and d23.max() == 21
    codes, dist = limited_distances(4, 4, 7)
    counts = np.bincount(dist)
    np.testing.assert_array_equal(counts, [1, 2, 4, 10, 24, 54, 107, 212])
    assert np.all(codes[1:] > codes[:-1])  # sorted, unique


def test_puzzle_4x4_beyond_radius_is_unknown():
    env = gym.make("torchrl_elm/SlidePuzzle-v0", rows=4, cols=4, scramble_depth=2).unwrapped
    env.reset(seed=0)
    far = tuple(range(15, -1, -1))  # reversed board: far more than 3 moves from the goal
    from envs.slide_puzzle import PuzzleState

    env.set_state(PuzzleState(far))
    assert env.goal_distance() is None
    np.testing.assert_allclose(env.q_star(0.5), 0.5 ** (2 + 2))  # lower bound depth + 2
