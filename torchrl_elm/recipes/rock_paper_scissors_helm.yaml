env: torchrl_elm/RockPaperScissors-v0
env_kwargs: {}  # the env's defaults: a uniform opponent, its current gesture shown
image_size: 32
model: helm
model_kwargs:
  hidden_sizes: [512]
  num_features: 2048
  scale_s: 10.0
ridge: 0.001
frames_per_batch: 1000
num_envs: 20
bellman_iterations: 1
init_random_frames: 4000
encoder_fit_frames: 4000
eval_interval: 1000
eval_first: 250  # geometric start, the same for every model of the task (BENCHMARKS.md)
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.0
frames: 15000
eps_frames: 3000
