# Tier "hard": a 3-link arm reaching any target (the env's other defaults: 24 joint steps, a
# radius of 0.1, 100 steps), otherwise target_reach_lrf. probe_q_star.py (20,000 states): 35%
# optimal actions held out (2 links: 39-41%) — the representation gap of tier "default", wider.
extends: target_reach_lrf
env_kwargs: {links: 3}
tags: [hard]
frames: 20000
eval_interval: 2000  # the hard tier: failing episodes are long, evaluations costly
