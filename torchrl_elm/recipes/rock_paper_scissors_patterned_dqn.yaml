# DQN baseline of tier "hard" rock_paper_scissors_patterned: rock_paper_scissors_dqn's settings
# (that task's sweep pick) on the same env settings, 2 stacked grayscale frames, budget and
# protocol as rock_paper_scissors_patterned_lrf. Not swept for the patterned opponent.
env: torchrl_elm/RockPaperScissors-v0
env_kwargs: {opponent: patterned, pattern: [0, 0, 1, 2]}
tags: [hard]
frame_stack: 2
grayscale: true
image_size: 32
model: dqn
model_kwargs: {channels: [32, 64], kernel_sizes: [5, 3], strides: [2, 2], hidden: [256]}
double_dqn: true
lr: 0.001
batch_size: 64
frames_per_batch: 200
num_envs: 20  # as this task's ELM recipes: batched collection costs no frames
updates_per_batch: 12
target_update_interval: 250
max_grad_norm: 10.0
init_random_frames: 2000
buffer_size: 50000
eval_first: 250
eval_interval: 1000
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.0
eps_frames: 3000
frames: 20000
