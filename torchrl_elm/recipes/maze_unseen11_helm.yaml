# Tier "hard": a new 11 x 11 maze every episode (generalisation to unseen layouts), otherwise
# maze_helm. probe_q_star.py (20,000 states) puts the optimal-action rate of held-out states at
# 25% (1,024 features, 44 px) — about chance: random features of the image do not encode the shortest
# path through a layout they have not seen (recipes/README.md, *Full difficulty*).
env: torchrl_elm/Maze-v0
env_kwargs: {size: 11, new_maze_each_episode: true}
tags: [hard]
image_size: 44  # 4 pixels a cell
model: helm
model_kwargs:
  hidden_sizes: [512]
  num_features: 1024
  scale_s: 10.0
ridge: 0.001
frames_per_batch: 1000
num_envs: 8
bellman_iterations: 10
init_random_frames: 4000
encoder_fit_frames: 4000
eval_interval: 2000  # the hard tier: failing episodes are long, evaluations costly
eval_first: 250
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.95
frames: 20000
eps_frames: 5000
