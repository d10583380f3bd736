# DQN baseline of tier "hard" object_sorting_shape6: object_sorting_shape_dqn on the same env
# settings, budget, protocol and frames (each frame's colour distance from its median colour, since
# 2026-12-24) as object_sorting_shape6_lrf. Not swept for 6 bins. Before, on grayscale frames, it
# held out 8.40 +- 1.11 with 90,000 frames and 0.96 +- 1.58 with 30,000 (on RGB frames, which
# lifted the 4-bin DQN from 8.90 to 9.76, seed 0 held out 0.8 after 30,000; 2026-12-21).
extends: object_sorting_shape_dqn
env_kwargs: {n_classes: 6}
tags: [hard]
frames: 90000
