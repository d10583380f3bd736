# DQN baseline of tier "hard" maze_unseen7: maze_dqn's settings (that task's sweep pick) on the
# same env settings, budget and protocol as maze_unseen7_helm. Not swept for unseen layouts.
env: torchrl_elm/Maze-v0
env_kwargs: {new_maze_each_episode: true}
tags: [hard]
image_size: 32
model: dqn
model_kwargs: {channels: [16, 32], kernel_sizes: [5, 3], strides: [2, 2], hidden: [128]}
double_dqn: true
lr: 0.0005
batch_size: 64
frames_per_batch: 200
num_envs: 8  # as this task's ELM recipes: batched collection costs no frames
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
gamma: 0.95
eps_frames: 10000
frames: 20000
