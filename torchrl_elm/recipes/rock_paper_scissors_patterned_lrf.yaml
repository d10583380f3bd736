# Tier "hard": a patterned opponent whose cycle repeats a gesture (rock, rock, paper, scissors),
# the previous round's gesture shown: one frame is ambiguous after a rock, two stacked frames
# (CatFrames) are not. On the first round of an episode the stack is one frame twice, so a rock
# shown then is a coin flip: the best policy averages 9.75 of 10 (threshold 9). Otherwise
# rock_paper_scissors_lrf, on grayscale frames (the gesture's shape is what carries the pattern).
env: torchrl_elm/RockPaperScissors-v0
env_kwargs: {opponent: patterned, pattern: [0, 0, 1, 2]}
tags: [hard]
frame_stack: 2
grayscale: true
image_size: 32
model: lrf
model_kwargs: {num_maps: 16, filter_size: 5, pool_size: 3, pool_stride: 3}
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
frames: 20000
eps_frames: 3000
