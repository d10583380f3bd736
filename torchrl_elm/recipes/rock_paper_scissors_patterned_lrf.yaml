# Tier "hard": a patterned opponent whose cycle repeats a gesture (rock, rock, paper, scissors),
# the previous round's gesture shown: one frame is ambiguous after a rock, two stacked frames
# (CatFrames) are not. On the first round of an episode the stack is one frame twice, so a rock
# shown then is a coin flip: the best policy averages 9.75 of 10 (threshold 9). Otherwise
# rock_paper_scissors_lrf, on grayscale frames (the gesture's shape is what carries the pattern),
# with 32 maps: 16 (this row's first benches) reached the threshold in 3/5 seeds; 32 and 64 (the
# base's) both reached it on seeds 0 and 1, 32 in 37-44 s and 64 in 126-144 s. Pooling windows of 9
# (since 2026-12-25, as object_sorting_shape_lrf): median 11,000 frames against 13,000 with 3, held
# out 9.36 against 9.19 (seeds 0-4; recipes/README.md, Tier "hard").
extends: rock_paper_scissors_lrf
model_kwargs: {num_maps: 32, filter_size: 5, pool_size: 9, pool_stride: 3}
env_kwargs: {opponent: patterned, pattern: [0, 0, 1, 2]}
tags: [hard]
frame_stack: 2
grayscale: true
frames: 20000
