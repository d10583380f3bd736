env: torchrl_elm/ObjectSorting-v0
env_kwargs: {n_classes: 4, sort_by: color}
image_size: 32
model: helm
model_kwargs:
  hidden_sizes: [512]
  num_features: 1024
  scale_s: 10.0
ridge: 0.001
frames_per_batch: 500
num_envs: 20
bellman_iterations: 1
init_random_frames: 500  # a recognition task: the encoder needs few frames (recipes/README.md)
encoder_fit_frames: 500
eval_interval: 1000
eval_first: 250  # geometric start, the same for every model of the task (BENCHMARKS.md)
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.0
frames: 15000
eps_frames: 3000
