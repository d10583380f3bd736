# Tier "hard": the 3 x 3 puzzle scrambled 20 moves deep, otherwise slide_puzzle_helm.
# probe_q_star.py (20,000 states): Q* RMSE 0.057 but 51% optimal actions held out (99.9% at
# depth 10); and at depth 10 a random policy solves 0.7% of episodes — an exploration gap first.
env: torchrl_elm/SlidePuzzle-v0
env_kwargs: {scramble_depth: 20}
tags: [hard]
image_size: 32
model: helm
model_kwargs:
  hidden_sizes: [512]
  num_features: 1024
  scale_s: 10.0
ridge: 0.001
frames_per_batch: 1000
num_envs: 20
bellman_iterations: 10
init_random_frames: 4000
encoder_fit_frames: 4000
eval_interval: 2000  # the hard tier: failing episodes are long, evaluations costly
eval_first: 250  # geometric start, the same for every model of the task (BENCHMARKS.md)
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.95
frames: 20000
eps_frames: 5000
