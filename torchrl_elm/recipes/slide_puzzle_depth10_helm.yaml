# Tier "default": scored on the env's own scramble depth 10, trained on a start curriculum —
# scrambles of 1 to 10 moves (min_scramble_depth: 1), evaluated at exactly 10 (eval_env_kwargs).
# Without it no episode at depth 10 reaches the goal within the budget (held-out success 0, the
# puzzle's depth curve). 4,096 H-ELM features: with 100 held-out episodes per depth (seed 0),
# success at depth 10 was 0.69 with slide_puzzle_helm's 1,024 features, 0.87 with 2,048, 0.93
# with 4,096, and 0.91 with 4,096 and 2,000-frame batches — half the solves, so about 60% of the
# training seconds. Ridge 1e-4 (1e-3 shrank Q toward 0 more with every move from the goal;
# 1e-5 and 1e-2 failed outright), 40,000 frames (recipes/README.md, Full difficulty).
# Half the training walks are the full 10 moves (full_depth_probability 0.5): with the uniform
# curriculum only 9% of training starts are 10 moves out where 89% of the scored ones are, a sixth
# of the scored boards were never visited in training (seed 4), and the greedy policy solved 76%
# of those against 96% of the boards seen 10 times or more. With half the walks full, the
# expected held-out success over every scored start (recipes/start_success.py) is 0.932-0.957
# (seeds 0-4, mean 0.951) against 0.897-0.910 (seeds 0, 3, 4), at a median 22,000 frames to
# threshold against 26,000; 0.75 of full walks: 0.929, 0.949 (seeds 3, 4); a curriculum of 5 to
# 10 moves found no reward at all on seed 4.
extends: slide_puzzle_helm
env_kwargs: {min_scramble_depth: 1, full_depth_probability: 0.5}
eval_env_kwargs: {min_scramble_depth: null, full_depth_probability: 0.0}
model_kwargs: {hidden_sizes: [512], num_features: 4096, scale_s: 10.0}
ridge: 1.0e-4
frames_per_batch: 2000
frames: 40000
eval_fresh_seeds: true  # every evaluation new starts: stop_streak's 3 passes are 3 independent tests
