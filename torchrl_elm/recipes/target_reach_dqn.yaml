# DQN baseline: TorchRL's DQNLoss (double DQN) with Adam and a hard target update, on the same env
# settings, image size and evaluation protocol as this task's ELM recipes.
# Tuned: the pick of its own sweep (lr x updates per batch x network, 3 seeds), median 38.9 s to
# the threshold against 69.0 s for the configured DQN of BENCHMARKS.md it held before (Adam 5e-4,
# the default network); recipes/results/dqn_sweep/target_reach.md.
env: torchrl_elm/TargetReach-v0
env_kwargs: {links: 2, joint_steps: 8, success_radius: 0.25, num_targets: 4, max_episode_steps: 20}
image_size: 32
model: dqn
model_kwargs: {channels: [16, 32], kernel_sizes: [5, 3], strides: [2, 2], hidden: [128]}
double_dqn: true
lr: 0.001
batch_size: 64
frames_per_batch: 200
num_envs: 1  # as this task's ELM recipes: batched collection costs no frames
updates_per_batch: 50
target_update_interval: 250
max_grad_norm: 10.0
init_random_frames: 2000
buffer_size: 50000
eval_first: 250
eval_interval: 1000
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.8
eps_frames: 4000
frames: 30000
