# DQN baseline of tier "hard" object_sorting_shape6: object_sorting_shape_dqn's settings on the
# same env settings, budget and protocol as object_sorting_shape6_lrf. Not swept for 6 bins.
env: torchrl_elm/ObjectSorting-v0
env_kwargs: {n_classes: 6}
tags: [hard]
image_size: 32
grayscale: true
model: dqn
model_kwargs: {channels: [32, 64], kernel_sizes: [5, 3], strides: [2, 2], hidden: [256]}
double_dqn: true
lr: 0.001
batch_size: 64
frames_per_batch: 200
num_envs: 20  # as this task's ELM recipe: batched collection costs no frames
updates_per_batch: 12
target_update_interval: 250
max_grad_norm: 10.0
init_random_frames: 2000
buffer_size: 50000
eval_first: 250
eval_interval: 2000
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.0
eps_frames: 3000
frames: 30000
