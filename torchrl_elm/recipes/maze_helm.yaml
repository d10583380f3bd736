env: torchrl_elm/Maze-v0
env_kwargs: {}
image_size: 32
model: helm
model_kwargs:
  hidden_sizes: [512]
  num_features: 1024
  scale_s: 10.0
ridge: 0.001
frames_per_batch: 1000
num_envs: 8  # 20 envs: same frames, but 1 of 5 seeds held out at 0.6 (recipes/README.md)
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
