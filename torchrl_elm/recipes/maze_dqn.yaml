# DQN baseline: TorchRL's DQNLoss (double DQN) with Adam and a hard target update, on the same env
# settings, image size and evaluation protocol as this task's ELM recipes.
# Tuned: the best of the maze sweep (lr 5e-4 x updates per batch x network, seed 0, 40k frames),
# recipes/results/dqn_sweep/maze.md, then of a warm-up sweep (500 or 2,000 frames, 3 seeds): 500
# solved 2 of 3 seeds, 2,000 one (recipes/results/dqn_sweep/maze_warmup.md).
env: torchrl_elm/Maze-v0
env_kwargs: {}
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
init_random_frames: 500
buffer_size: 50000
eval_first: 250
eval_interval: 1000
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.95
eps_frames: 10000
frames: 40000
