"""Every difficulty knob changes what it says it changes."""

from __future__ import annotations

import numpy as np
import pytest

from envs.maze import generate_maze
from envs.slide_puzzle import goal_state
from tests.envs.helpers import make


def _starts(env, n=20):
    return [env.reset(seed=s)[0] for s in range(n)]


# -- TargetReach ---------------------------------------------------------------------------
@pytest.mark.parametrize("links", [2, 3])
def test_reach_links(links):
    env = make("torchrl_elm/TargetReach-v0", links=links)
    env.reset(seed=0)
    assert env.action_space.n == 2 * links + 1
    assert len(env.unwrapped.get_state().joints) == links


@pytest.mark.parametrize("joint_steps", [12, 36])
def test_reach_joint_steps_bound_distances(joint_steps):
    env = make("torchrl_elm/TargetReach-v0", links=2, joint_steps=joint_steps)
    distances = []
    for seed in range(30):
        env.reset(seed=seed)
        distances.append(env.unwrapped.goal_distance())
        assert max(env.unwrapped.get_state().joints) < joint_steps
    assert 1 <= min(distances) and max(distances) <= 2 * joint_steps // 2


def test_reach_success_radius_grows_goal_set():
    sizes = []
    for radius in (0.05, 0.3):
        env = make("torchrl_elm/TargetReach-v0", success_radius=radius)
        env.reset(seed=0)
        sizes.append(len(env.unwrapped.goal_configurations()))
    assert sizes[0] < sizes[1]


def test_reach_num_targets_draws_every_target_from_one_fixed_set():
    env = make("torchrl_elm/TargetReach-v0", links=2, joint_steps=8, num_targets=3)
    same = make("torchrl_elm/TargetReach-v0", links=2, joint_steps=8, num_targets=3)
    other = make("torchrl_elm/TargetReach-v0", links=2, joint_steps=8, num_targets=3, target_set_seed=1)
    allowed = {tuple(t) for t in env.unwrapped.target_set.tolist()}
    assert len(allowed) == 3
    assert allowed == {tuple(t) for t in same.unwrapped.target_set.tolist()}
    assert allowed != {tuple(t) for t in other.unwrapped.target_set.tolist()}
    seen = set()
    for seed in range(40):
        env.reset(seed=seed)
        seen.add(env.unwrapped.get_state().target)
    assert seen == allowed  # every episode's target is in the set, and all three occur


def test_reach_random_targets_by_default():
    env = make("torchrl_elm/TargetReach-v0", links=2, joint_steps=8)
    assert env.unwrapped.target_set is None
    targets = set()
    for seed in range(40):
        env.reset(seed=seed)
        targets.add(env.unwrapped.get_state().target)
    assert len(targets) > 20


# -- Maze ----------------------------------------------------------------------------------
@pytest.mark.parametrize("size", [5, 15])
def test_maze_size(size):
    env = make("torchrl_elm/Maze-v0", size=size)
    env.reset(seed=0)
    is_open = generate_maze(size, 0)
    assert is_open.shape == (size, size, 4)
    # a perfect maze is a spanning tree: size**2 - 1 passages, every cell reachable
    assert is_open.sum() == 2 * (size * size - 1)
    assert 0 < env.unwrapped.goal_distance() < size * size
    assert env.unwrapped.get_state().goal == (size - 1, size - 1)


def test_maze_fixed_layout_vs_new_maze_each_episode():
    fixed = make("torchrl_elm/Maze-v0", maze_seed=3)
    layouts = {(fixed.reset(seed=s), fixed.unwrapped.get_state().layout_seed)[1] for s in range(5)}
    assert layouts == {3}
    other = make("torchrl_elm/Maze-v0", maze_seed=4)
    other.reset(seed=0)
    assert not np.array_equal(generate_maze(7, 3), generate_maze(7, 4))
    fresh = make("torchrl_elm/Maze-v0", new_maze_each_episode=True)
    layouts = {(fresh.reset(seed=s), fresh.unwrapped.get_state().layout_seed)[1] for s in range(5)}
    assert len(layouts) == 5


def test_maze_random_goal():
    env = make("torchrl_elm/Maze-v0", random_goal=True)
    goals = {(env.reset(seed=s), env.unwrapped.get_state().goal)[1] for s in range(20)}
    assert len(goals) > 5
    for s in range(20):
        env.reset(seed=s)
        assert env.unwrapped.get_state().agent != env.unwrapped.get_state().goal


# -- SlidePuzzle ---------------------------------------------------------------------------
@pytest.mark.parametrize(("rows", "cols"), [(2, 2), (2, 3), (3, 3), (4, 4)])
def test_puzzle_shape(rows, cols):
    env = make("torchrl_elm/SlidePuzzle-v0", rows=rows, cols=cols, scramble_depth=5)
    env.reset(seed=0)
    tiles = env.unwrapped.get_state().tiles
    assert sorted(tiles) == list(range(rows * cols)) and tiles != goal_state(rows, cols)


@pytest.mark.parametrize("depth", [1, 3, 12])
def test_puzzle_scramble_depth_bounds_distance(depth):
    env = make("torchrl_elm/SlidePuzzle-v0", scramble_depth=depth)
    distances = []
    for seed in range(20):
        env.reset(seed=seed)
        distances.append(env.unwrapped.goal_distance())
    assert 1 <= min(distances) and max(distances) <= depth
    if depth == 1:
        assert set(distances) == {1}


def test_puzzle_min_scramble_depth_draws_every_depth_of_its_range():
    ranged = make("torchrl_elm/SlidePuzzle-v0", scramble_depth=12, min_scramble_depth=1)
    fixed = make("torchrl_elm/SlidePuzzle-v0", scramble_depth=12, min_scramble_depth=12)
    default = make("torchrl_elm/SlidePuzzle-v0", scramble_depth=12)
    distances = []
    for seed in range(200):
        ranged.reset(seed=seed)
        distances.append(ranged.unwrapped.goal_distance())
        fixed.reset(seed=seed)
        default.reset(seed=seed)
        assert fixed.unwrapped.get_state() == default.unwrapped.get_state()  # the range of one depth is the default walk
    assert max(distances) <= 12 and np.mean(np.array(distances) <= 2) > 0.1  # plain depth 12 is rarely that close
    assert {1, 2}.issubset(distances) and max(distances) >= 8


def test_puzzle_full_depth_probability_draws_that_share_of_full_walks():
    def share_at_distance_10(probability):
        env = make("torchrl_elm/SlidePuzzle-v0", scramble_depth=10, min_scramble_depth=1,
                   full_depth_probability=probability)
        distances = []
        for seed in range(400):
            env.reset(seed=seed)
            distances.append(env.unwrapped.goal_distance())
        return np.mean(np.array(distances) == 10)

    # a 10-move walk ends 10 moves out ~89% of the time, a uniform 1..10 walk ~9%
    assert share_at_distance_10(0.0) < 0.15 and 0.38 < share_at_distance_10(0.5) < 0.6
    assert share_at_distance_10(1.0) > 0.8
    plain = make("torchrl_elm/SlidePuzzle-v0", scramble_depth=10, min_scramble_depth=1)
    zero = make("torchrl_elm/SlidePuzzle-v0", scramble_depth=10, min_scramble_depth=1, full_depth_probability=0.0)
    for seed in range(20):  # 0 draws nothing more: the curriculum's boards are what they were
        plain.reset(seed=seed)
        zero.reset(seed=seed)
        assert plain.unwrapped.get_state() == zero.unwrapped.get_state()


def test_puzzle_tile_numbers_change_the_image():
    env = make("torchrl_elm/SlidePuzzle-v0", scramble_depth=1)
    obs, _ = env.reset(seed=0)
    obs2, *_ = env.step(env.unwrapped.optimal_actions()[0])
    assert not np.array_equal(obs, obs2)


# -- ObjectSorting -------------------------------------------------------------------------
@pytest.mark.parametrize("sort_by", ["shape", "color"])
def test_sorting_sort_by(sort_by):
    env = make("torchrl_elm/ObjectSorting-v0", sort_by=sort_by, n_classes=3)
    env.reset(seed=0)
    for _ in range(9):
        item = env.unwrapped.get_state().item
        label = item.shape if sort_by == "shape" else item.color
        assert env.unwrapped.optimal_actions() == [label] and label < 3
        _, reward, *_ = env.step(label)
        assert reward == 1.0


@pytest.mark.parametrize("n_classes", [2, 6])
def test_sorting_n_classes(n_classes):
    env = make("torchrl_elm/ObjectSorting-v0", n_classes=n_classes)
    env.reset(seed=0)
    assert env.action_space.n == n_classes
    labels = set()
    for _ in range(60):
        labels.add(env.unwrapped.optimal_actions()[0])
        _, _, terminated, _, _ = env.step(0)
        if terminated:
            env.reset()
    assert labels == set(range(n_classes))


def test_sorting_objects_per_episode_and_wrong_bin():
    env = make("torchrl_elm/ObjectSorting-v0", objects_per_episode=4)
    env.reset(seed=0)
    wrong = (env.unwrapped.optimal_actions()[0] + 1) % env.action_space.n
    _, reward, terminated, _, info = env.step(wrong)
    assert reward == -1.0 and not info["correct"] and not terminated
    for _ in range(3):
        _, _, terminated, _, info = env.step(env.unwrapped.optimal_actions()[0])
    assert terminated and not info["is_success"]  # one mistake spoils the episode


# -- RockPaperScissors ---------------------------------------------------------------------
def _moves(env, n):
    env.reset(seed=0)
    moves = []
    for _ in range(n):
        _, _, terminated, _, info = env.step(0)
        moves.append(int(info["opponent_move"]))
        if terminated:
            env.reset()
    return np.array(moves)


def test_rps_uniform_and_biased_frequencies():
    uniform = np.bincount(_moves(make("torchrl_elm/RockPaperScissors-v0"), 3000), minlength=3)
    np.testing.assert_allclose(uniform / 3000, 1 / 3, atol=0.04)
    env = make("torchrl_elm/RockPaperScissors-v0", opponent="biased", probs=(0.7, 0.2, 0.1))
    biased = np.bincount(_moves(env, 3000), minlength=3)
    np.testing.assert_allclose(biased / 3000, (0.7, 0.2, 0.1), atol=0.04)


def test_rps_patterned_reveals_previous_move():
    env = make("torchrl_elm/RockPaperScissors-v0", opponent="patterned", pattern=(0, 0, 1, 2))
    env.reset(seed=1)
    assert env.unwrapped.reveal == "previous"
    for _ in range(8):
        state = env.unwrapped.get_state()
        _, _, terminated, _, info = env.step(0)
        assert int(info["opponent_move"]) == (0, 0, 1, 2)[state.phase]
        assert env.unwrapped.get_state().shown == int(info["opponent_move"])


def test_rps_reveal_current_shows_this_rounds_move():
    env = make("torchrl_elm/RockPaperScissors-v0", opponent="patterned", reveal="current")
    env.reset(seed=0)
    shown = env.unwrapped.get_state().shown
    _, reward, _, _, info = env.step((shown + 1) % 3)
    assert int(info["opponent_move"]) == shown and reward == 1.0


def test_rps_rounds_and_uniform_previous_is_unlearnable():
    env = make("torchrl_elm/RockPaperScissors-v0", rounds=3, reveal="previous")
    env.reset(seed=0)
    np.testing.assert_allclose(env.unwrapped.q_star(0.9), 0.0)
    assert env.unwrapped.optimal_actions() == [0, 1, 2]
    terminated = [env.step(0)[2] for _ in range(3)]
    assert terminated == [False, False, True]


def test_procedural_variation():
    for env_id in ("torchrl_elm/RockPaperScissors-v0", "torchrl_elm/ObjectSorting-v0"):
        frames = np.stack(_starts(make(env_id), 10)).astype(np.int64)
        assert frames.std(axis=0).mean() > 10  # pose / lighting / colour vary
