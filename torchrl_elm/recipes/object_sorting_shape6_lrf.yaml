# Tier "hard": sorting by shape into 6 bins, otherwise object_sorting_shape_lrf. probe_q_star.py
# (20,000 states): 67% optimal actions held out (4 bins: 86%); CH-ELM with 4,096 features: 66%.
extends: object_sorting_shape_lrf
env_kwargs: {n_classes: 6}
tags: [hard]
frames: 30000
