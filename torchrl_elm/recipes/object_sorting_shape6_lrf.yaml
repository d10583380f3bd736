# Tier "hard": sorting by shape into 6 bins, otherwise object_sorting_shape_lrf (its colour-distance
# frames since 2026-12-24, its pooling windows of 9 since 2026-12-25). probe_q_star.py (20,000
# states): 86.2% optimal actions held out with windows of 9, 79.4% with 3, on the distance map, 67%
# on grayscale (4 bins: 98.1%, 96.6% / 86%); CH-ELM with 4,096 features: 66%. 90,000
# frames since 2026-12-24 (30,000 before, where neither side reached the threshold); on grayscale
# frames, with that budget, the DQN reached it in 5/5 seeds (median 62,000 frames) and this recipe
# in none, its return flat at ~7 from 50,000 frames; with windows of 9 both sides pass 5/5 in the
# same seconds, the DQN holding out more (recipes/README.md, Tier "hard").
extends: object_sorting_shape_lrf
env_kwargs: {n_classes: 6}
tags: [hard]
frames: 90000
