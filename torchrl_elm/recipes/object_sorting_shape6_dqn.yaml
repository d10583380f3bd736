# DQN baseline of tier "hard" object_sorting_shape6: object_sorting_shape_dqn on the same env
# settings, budget and protocol as object_sorting_shape6_lrf. Not swept for 6 bins.
extends: object_sorting_shape_dqn
env_kwargs: {n_classes: 6}
tags: [hard]
frames: 30000
