env: torchrl_elm/RockPaperScissors-v0
env_kwargs: {}  # the env's defaults: a uniform opponent, its current gesture shown
image_size: 32
model: lrf
# 64 maps (6,400 features): 16 maps held out a success of 0.72 (seeds 0-4), 32 maps 0.89, 64 maps
# 0.98, all passing at 500 frames. Solved in the kernel (dual) form while actions hold under
# 3,200 transitions, so the wider layer costs little.
model_kwargs: {num_maps: 64, filter_size: 5, pool_size: 3, pool_stride: 3}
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
