env: torchrl_elm/TargetReach-v0
env_kwargs: {links: 2, joint_steps: 8, success_radius: 0.25, num_targets: 4, max_episode_steps: 20}
image_size: 32
model: helm
model_kwargs:
  hidden_sizes: [512]
  num_features: 1024
  scale_s: 10.0
ridge: 0.001
frames_per_batch: 1000
num_envs: 1  # 20 envs took 1,000 more frames to threshold (recipes/README.md)
bellman_iterations: 10
init_random_frames: 2000
encoder_fit_frames: 2000
eval_interval: 1000
eval_first: 250  # geometric start, the same for every model of the task (BENCHMARKS.md)
eval_episodes: 20
stop_on_solve: true
stop_streak: 3
gamma: 0.8
frames: 12000
eps_frames: 4000
