# Tier "hard": sorting by shape into 6 bins, otherwise object_sorting_shape_lrf (its colour-distance
# frames since 2026-12-24). probe_q_star.py (20,000 states): 79.4% optimal actions held out on the
# distance map, 67% on grayscale (4 bins: 96.6% / 86%); CH-ELM with 4,096 features: 66%. 90,000
# frames since 2026-12-24 (30,000 before, where neither side reached the threshold); on grayscale
# frames, with that budget, the DQN reached it in 5/5 seeds (median 62,000 frames) and this recipe
# in none, its return flat at ~7 from 50,000 frames (recipes/README.md, Tier "hard").
extends: object_sorting_shape_lrf
env_kwargs: {n_classes: 6}
tags: [hard]
frames: 90000
