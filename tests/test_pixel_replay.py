"""The DQN's replay keeps images as bytes: a quarter of the memory, the same frames back, checkpoints of either form."""

from __future__ import annotations

import torch

from torchrl_elm.config import load_config
from torchrl_elm.learners.gradient import GradientLearner
from torchrl_elm.pipeline import make_env
from torchrl_elm.resume_state import replay_state, restore_replay

SMALL = {"model_kwargs": {"channels": [4], "kernel_sizes": [3], "strides": [2], "hidden": [8]}, "batch_size": 8, "updates_per_batch": 1}


def _learner(env_id: str, **values) -> tuple[GradientLearner, object]:
    cfg = load_config(env=env_id, model="dqn", **(SMALL if env_id != "CartPole-v1" else {}), **values)
    env = make_env(cfg, seed=0)
    return GradientLearner(cfg, env), env


def test_pixels_are_stored_as_bytes_and_sampled_as_the_frames_they_were():
    learner, env = _learner("torchrl_elm/Maze-v0", image_size=20)  # resized: not a multiple of 1/255
    batch = learner.store(env.rollout(30, break_when_any_done=False))
    stored = learner.buffer.storage[: len(learner.buffer)]
    assert stored["pixels"].dtype == stored["next", "pixels"].dtype == torch.uint8
    assert stored["pixels"].shape == batch["pixels"].shape == (30, 3, 20, 20)
    back = learner.buffer.transform(stored.clone())
    assert back["pixels"].dtype == torch.float32
    assert (back["pixels"] - batch["pixels"]).abs().max() <= 1 / 510 + 1e-6
    assert (back["next", "pixels"] - batch["next", "pixels"]).abs().max() <= 1 / 510 + 1e-6
    sample = learner.buffer.sample()
    assert sample["pixels"].dtype == torch.float32 and 0.0 <= sample["pixels"].min() <= sample["pixels"].max() <= 1.0
    assert set(learner.update()) == {"loss", "q_mean", "td_error_rmse"}


def test_vector_observations_are_stored_as_they_are():
    learner, env = _learner("CartPole-v1")
    batch = learner.store(env.rollout(10))
    stored = learner.buffer.storage[: len(learner.buffer)]
    assert stored["observation"].dtype == torch.float32
    assert torch.equal(stored["observation"], batch["observation"])


def test_a_replay_saved_as_bytes_or_as_floats_is_restored_as_bytes():
    learner, env = _learner("torchrl_elm/Maze-v0")
    learner.store(env.rollout(12, break_when_any_done=False))
    state = replay_state(learner.buffer)
    as_bytes = learner.buffer.storage[:12]["pixels"].clone()
    restored, _ = _learner("torchrl_elm/Maze-v0")
    restore_replay(restored.buffer, state)
    assert torch.equal(restored.buffer.storage[:12]["pixels"], as_bytes)
    older = {**state, "rows": {**state["rows"], "pixels": as_bytes.float() / 255}}  # a checkpoint from before bytes
    from_floats, _ = _learner("torchrl_elm/Maze-v0")
    restore_replay(from_floats.buffer, older)
    assert torch.equal(from_floats.buffer.storage[:12]["pixels"], as_bytes)
