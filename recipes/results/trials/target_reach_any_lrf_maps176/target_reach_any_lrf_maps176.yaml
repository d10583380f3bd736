# target_reach_any_lrf with 176 maps pooled at stride 5 (6,336 features, as many as the recipe's 64
# at stride 3): the windows of 27 overlap less, and more random filters give more distinct features.
# recipes/probe_q_star.py: 88.3% optimal actions (54.5% one step from the goal) against 86.4% (36.4%).
extends: target_reach_any_lrf
model_kwargs: {num_maps: 176, filter_size: 5, pool_size: 27, pool_stride: 5}
