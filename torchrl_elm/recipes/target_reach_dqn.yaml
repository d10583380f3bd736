# DQN baseline: TorchRL's DQNLoss (double DQN) with Adam and a hard target update, on the same env
# settings, image size and evaluation protocol as this task's ELM recipes.
# Tuned: the pick of its sweeps (lr x updates per batch x network, then warm-up {260, 1,000,
# 2,000} x updates {50, 100}, 3 seeds each): the small network, 50 updates per batch and a
# 1,000-frame warm-up, median 22.4 s to the threshold against 45.0 s with 2,000 in the same sweep;
# recipes/results/dqn_sweep/target_reach.md and target_reach_warmup.md.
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
init_random_frames: 1000
buffer_size: 50000
eval_first: 250
eval_interval: 1000
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.8
eps_frames: 4000
frames: 30000
