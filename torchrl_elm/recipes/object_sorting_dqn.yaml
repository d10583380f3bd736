# DQN baseline: TorchRL's DQNLoss (double DQN) with Adam and a hard target update, on the same env
# settings, image size and evaluation protocol as this task's ELM recipes.
# Tuned: the pick of its sweeps (lr x updates per batch x network x warm-up, 3 seeds): with a
# 260-frame warm-up (the ELM's), the small network and 12 updates per batch, median 0.8 s to the
# threshold against 3.3 s with the 2,000-frame warm-up and default network it held before;
# recipes/results/dqn_sweep/object_sorting.md and object_sorting_warmup260.md.
env: torchrl_elm/ObjectSorting-v0
env_kwargs: {n_classes: 4, sort_by: color}
image_size: 32
model: dqn
model_kwargs: {channels: [16, 32], kernel_sizes: [5, 3], strides: [2, 2], hidden: [128]}
double_dqn: true
lr: 0.001
batch_size: 64
frames_per_batch: 200
num_envs: 20  # as this task's ELM recipes: batched collection costs no frames
updates_per_batch: 12
target_update_interval: 250
max_grad_norm: 10.0
init_random_frames: 260
buffer_size: 50000
eval_first: 250
eval_interval: 1000
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.0
eps_frames: 3000
frames: 30000
