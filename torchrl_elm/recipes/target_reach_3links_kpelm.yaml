# Tier "hard": a 3-link arm reaching any target (the env's other defaults: 24 joint steps, a
# radius of 0.1, 100 steps), otherwise target_reach_any_kpelm. probe_q_star.py (20,000 states): KP-ELM's
# keypoints (the 2-link recipe's: temperature 1.0, input scale 2) fit the exact Q* with 68% optimal
# actions held out (63% at temperature 0.3; LRF-ELM's pooled features 35%; 2 links 89%).
extends: target_reach_any_kpelm
env_kwargs: {links: 3}
tags: [hard]
