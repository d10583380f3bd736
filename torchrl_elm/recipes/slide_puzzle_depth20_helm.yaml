# Tier "hard": the 3 x 3 puzzle scrambled 20 moves deep, otherwise slide_puzzle_helm.
# probe_q_star.py (20,000 states): Q* RMSE 0.057 but 51% optimal actions held out (99.9% at
# depth 10); and at depth 10 a random policy solves 0.7% of episodes — an exploration gap first.
extends: slide_puzzle_helm
env_kwargs: {scramble_depth: 20}
tags: [hard]
frames: 20000
eval_interval: 2000  # the hard tier: failing episodes are long, evaluations costly
