# Tier "hard": a 3-link arm reaching any target (the env's other defaults: 24 joint steps, a
# radius of 0.1), otherwise target_reach_lrf. probe_q_star.py (20,000 states): 35% optimal
# actions held out (2 links: 39-41%) — the representation gap of tier "default", wider.
env: torchrl_elm/TargetReach-v0
env_kwargs: {links: 3}
tags: [hard]
image_size: 32
model: lrf
model_kwargs: {num_maps: 16, filter_size: 5, pool_size: 3, pool_stride: 3}
ridge: 0.01
frames_per_batch: 1000
num_envs: 1
bellman_iterations: 10
init_random_frames: 2000
encoder_fit_frames: 2000
eval_interval: 2000  # the hard tier: failing episodes are long, evaluations costly
eval_first: 250  # geometric start, the same for every model of the task (BENCHMARKS.md)
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.8
frames: 20000
eps_frames: 4000
