# Tier "default": scored on the env's own scramble depth 10, trained on a start curriculum —
# scrambles of 1 to 10 moves (min_scramble_depth: 1), evaluated at exactly 10 (eval_env_kwargs).
# Without it no episode at depth 10 reaches the goal within the budget (held-out success 0, the
# puzzle's depth curve). 4,096 H-ELM features: with 100 held-out episodes per depth (seed 0),
# success at depth 10 was 0.69 with slide_puzzle_helm's 1,024 features, 0.87 with 2,048, 0.93
# with 4,096, and 0.91 with 4,096 and 2,000-frame batches — half the solves, so about 60% of the
# training seconds. Ridge 1e-4 (1e-3 shrank Q toward 0 more with every move from the goal;
# 1e-5 and 1e-2 failed outright), 40,000 frames (recipes/README.md, Full difficulty).
extends: slide_puzzle_helm
env_kwargs: {min_scramble_depth: 1}
eval_env_kwargs: {min_scramble_depth: null}
model_kwargs: {hidden_sizes: [512], num_features: 4096, scale_s: 10.0}
ridge: 1.0e-4
frames_per_batch: 2000
frames: 40000
eval_fresh_seeds: true  # every evaluation new starts: stop_streak's 3 passes are 3 independent tests
