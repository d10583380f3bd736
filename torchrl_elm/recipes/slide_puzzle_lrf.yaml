env: torchrl_elm/SlidePuzzle-v0
env_kwargs: {scramble_depth: 6}
image_size: 32
model: lrf
model_kwargs: {num_maps: 16, filter_size: 5, pool_size: 3, pool_stride: 3}
ridge: 0.001
frames_per_batch: 1000
num_envs: 20
bellman_iterations: 10
init_random_frames: 4000
encoder_fit_frames: 4000
eval_interval: 1000
eval_first: 250  # geometric start, the same for every model of the task (BENCHMARKS.md)
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.95
frames: 12000
eps_frames: 5000
