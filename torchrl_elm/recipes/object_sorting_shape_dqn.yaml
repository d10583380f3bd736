# DQN baseline of tier "default" object sorting (by shape): the settings of object_sorting_dqn
# (that task's sweep pick) on the same env settings and protocol as object_sorting_shape_lrf, on
# the LRF recipe's frames since 2026-12-24 (each frame's colour distance from its median colour,
# median_color_distance): seeds 0 and 1 reached the threshold at 10,000 and 14,000 frames and held
# out 10.0 and 10.0, where on RGB frames they took 26,000 and 24,000 (held out 9.3-10.0 over 5
# seeds) and on grayscale ones held out 8.90 +- 0.15 (recipes/README.md, A silhouette for the
# global features). Each model takes the frames it learns best from. Not swept otherwise.
env: torchrl_elm/ObjectSorting-v0
env_kwargs: {}  # the env's defaults: sort_by shape, 4 classes
image_size: 32
grayscale: false
median_color_distance: true
model: dqn
model_kwargs: {channels: [32, 64], kernel_sizes: [5, 3], strides: [2, 2], hidden: [256]}
double_dqn: true
lr: 0.001
batch_size: 64
frames_per_batch: 200
num_envs: 20  # as this task's ELM recipe: batched collection costs no frames
updates_per_batch: 12
target_update_interval: 250
max_grad_norm: 10.0
init_random_frames: 2000
buffer_size: 50000
eval_first: 250
eval_interval: 2000
eval_episodes: 20
eval_fresh_seeds: true  # every evaluation new starts: stop_streak's 3 passes are 3 independent tests
stop_on_solve: true
stop_streak: 3
gamma: 0.0
eps_frames: 3000
frames: 60000
