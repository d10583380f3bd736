# Tier "default": scored on the env's own scramble depth 10, trained on a start curriculum —
# scrambles of 1 to 10 moves (min_scramble_depth: 1), evaluated at exactly 10 (eval_env_kwargs).
# Without it no episode at depth 10 reaches the goal within the budget (held-out success 0, the
# puzzle's depth curve); probe_q_star.py: the features fit Q* at depth 10 (99.9% optimal actions),
# so what is left is fitted-Q's estimate. Ridge 1e-4 (1e-3 shrank Q toward 0 more with every
# move from the goal, -0.11 at 9 moves; 1e-5 and 1e-2 failed outright), 40,000 frames.
# Scrambles of 6-10 did better on seeds 0-2 but left seed 4 without one success in 400 episodes:
# the short scrambles are what guarantees rewards to learn from (recipes/README.md).
extends: slide_puzzle_helm
env_kwargs: {min_scramble_depth: 1}
eval_env_kwargs: {min_scramble_depth: null}
ridge: 1.0e-4
frames: 40000
