# Tier "default": the env's own settings, sorting 4 classes by SHAPE (colour, rotation, size and
# lighting are nuisances). LRF-ELM with 32 maps on each frame's colour distance from its median
# colour (median_color_distance: one channel where the object is bright whatever its colour):
# probe_q_star.py put the optimal-action rate of held-out states at 52% (16 maps, RGB), 81%
# (16 maps, gray), 86% (32 maps, gray) and 96.6% (32 maps, the distance map, pooling 3) with
# 20,000 states; the threshold needs ~90%. Pooling windows of 9 (stride 3, since 2026-12-25) span
# most of the object: 98.1% with 20,000 states, and 93.1% against 87.0% with 5,000, the
# frames a run has when it stops (pooling 5, 7, 11, 13: 89.8%, 91.4%, 93.3%, 92.3%; 64 maps no
# better). On grayscale frames (until 2026-12-24) 5/5 seeds held out 8.22 +- 0.45 (recipes/README.md,
# A silhouette for the global features).
env: torchrl_elm/ObjectSorting-v0
env_kwargs: {}  # the env's defaults: sort_by shape, 4 classes
image_size: 32
grayscale: false
median_color_distance: true
model: lrf
model_kwargs: {num_maps: 32, filter_size: 5, pool_size: 9, pool_stride: 3}
ridge: 0.001
frames_per_batch: 2000  # 3,200 features: a solve costs seconds, so fewer, larger batches
num_envs: 20
bellman_iterations: 1
init_random_frames: 500
encoder_fit_frames: 500
eval_interval: 2000
eval_first: 250  # geometric start, the same for every model of the task (BENCHMARKS.md)
eval_episodes: 20
eval_fresh_seeds: true  # every evaluation new starts: stop_streak's 3 passes are 3 independent tests
stop_on_solve: true
stop_streak: 3
gamma: 0.0
frames: 60000
eps_frames: 3000
