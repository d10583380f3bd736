# DQN baseline: TorchRL's DQNLoss (double DQN) with Adam and a hard target update, on the same env
# settings, image size and evaluation protocol as this task's ELM recipes.
# The maze sweep's pick (the other navigation task); the puzzle's own sweep (lr {5e-4, 1e-3} x network
# {small, default}, 50 updates per batch, 3 seeds; recipes/results/dqn_sweep/slide_puzzle.md) ranks it first.
# Its warm-up sweep (500 or 2,000 frames, 3 seeds; slide_puzzle_warmup.md): 500 solved 2 of 3 seeds
# in a median 109 s, 2,000 none.
env: torchrl_elm/SlidePuzzle-v0
env_kwargs: {scramble_depth: 6}
image_size: 32
model: dqn
model_kwargs: {channels: [16, 32], kernel_sizes: [5, 3], strides: [2, 2], hidden: [128]}
double_dqn: true
lr: 0.0005
batch_size: 64
frames_per_batch: 200
num_envs: 20  # as this task's ELM recipes: batched collection costs no frames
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
