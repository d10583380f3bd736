env: torchrl_elm/ObjectSorting-v0
env_kwargs: {n_classes: 4, sort_by: color}
image_size: 32
model: lrf
model_kwargs: {num_maps: 16, filter_size: 5, pool_size: 3, pool_stride: 3}
ridge: 0.001
# 260 frames (13 steps of the 20 envs, the first evaluation point at eval_first 250): 3 of 5
# seeds pass at the first evaluation, the others at 520; with 500 every seed passed at 500 frames
# (recipes/README.md, *Why these settings*). The DQN takes the same warm-up (its sweep's pick).
frames_per_batch: 260
num_envs: 20
bellman_iterations: 1
init_random_frames: 260
encoder_fit_frames: 260
eval_interval: 1000
eval_first: 250  # geometric start, the same for every model of the task (BENCHMARKS.md)
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.0
frames: 15000
eps_frames: 3000
