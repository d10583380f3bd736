# Tier "hard": sorting by shape into 6 bins, otherwise object_sorting_shape_lrf. probe_q_star.py
# (20,000 states): 67% optimal actions held out (4 bins: 86%); CH-ELM with 4,096 features: 66%.
env: torchrl_elm/ObjectSorting-v0
env_kwargs: {n_classes: 6}
tags: [hard]
image_size: 32
grayscale: true
model: lrf
model_kwargs: {num_maps: 32, filter_size: 5, pool_size: 3, pool_stride: 3}
ridge: 0.001
frames_per_batch: 2000  # 3,200 features: a solve costs seconds, so fewer, larger batches
num_envs: 20
bellman_iterations: 1
init_random_frames: 500
encoder_fit_frames: 500
eval_interval: 2000
eval_first: 250  # geometric start, the same for every model of the task (BENCHMARKS.md)
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.0
frames: 30000
eps_frames: 3000
