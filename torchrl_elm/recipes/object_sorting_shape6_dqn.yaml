# DQN baseline of tier "hard" object_sorting_shape6: object_sorting_shape_dqn on the same env
# settings, budget and protocol as object_sorting_shape6_lrf. Not swept for 6 bins. Grayscale
# frames, as in its hard-tier bench (held out 0.96 +- 1.58): on RGB frames, which lifted the
# 4-bin DQN from 8.90 to 9.76, seed 0 held out 0.8 after its 30,000 frames (2026-12-21). 90,000
# frames since 2026-12-24, as object_sorting_shape6_lrf.
extends: object_sorting_shape_dqn
env_kwargs: {n_classes: 6}
grayscale: true
tags: [hard]
frames: 90000
