# Tier "hard": a patterned opponent whose cycle repeats a gesture (rock, rock, paper, scissors),
# the previous round's gesture shown: one frame is ambiguous after a rock, two stacked frames
# (CatFrames) are not. On the first round of an episode the stack is one frame twice, so a rock
# shown then is a coin flip: the best policy averages 9.75 of 10 (threshold 9). Otherwise
# rock_paper_scissors_lrf, on grayscale frames (the gesture's shape is what carries the pattern),
# with the 16 maps that recipe held when this tier's row was measured (it has 64 since).
extends: rock_paper_scissors_lrf
model_kwargs: {num_maps: 16, filter_size: 5, pool_size: 3, pool_stride: 3}
env_kwargs: {opponent: patterned, pattern: [0, 0, 1, 2]}
tags: [hard]
frame_stack: 2
grayscale: true
frames: 20000
