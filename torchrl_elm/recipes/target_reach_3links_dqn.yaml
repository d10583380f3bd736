# DQN baseline of tier "hard" target_reach_3links: target_reach_dqn's settings (that task's sweep
# pick) on the same env settings, budget and protocol as target_reach_3links_lrf. Not swept for 3 links.
env: torchrl_elm/TargetReach-v0
env_kwargs: {links: 3}
tags: [hard]
image_size: 32
model: dqn
model_kwargs: {channels: [32, 64], kernel_sizes: [5, 3], strides: [2, 2], hidden: [256]}
double_dqn: true
lr: 0.0005
batch_size: 64
frames_per_batch: 200
num_envs: 1
updates_per_batch: 50
target_update_interval: 250
max_grad_norm: 10.0
init_random_frames: 2000
buffer_size: 50000
eval_first: 250
eval_interval: 2000  # the hard tier: failing episodes are long, evaluations costly
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.8
eps_frames: 4000
frames: 20000
