env: CartPole-v1
model: elm
model_kwargs: {num_features: 1024, input_scale: 2.0}
ridge: 0.001
gamma: 0.99
bellman_iterations: 30
frames: 30000
frames_per_batch: 500
num_envs: 1  # 2 or 10 envs took 3,000 more frames to threshold (recipes/README.md)
init_random_frames: 500
encoder_fit_frames: 500
eps_frames: 5000
eval_interval: 5000
eval_first: 250  # geometric start, the same for every model of the task (BENCHMARKS.md)
eval_episodes: 10
threshold: 475.0
stop_on_solve: true
stop_streak: 3
