# Tier "hard" for CH-ELM: the 3-link arm reaching any target (24 joint steps, a radius of 0.1,
# 100 steps), otherwise target_reach_any_chelm: KP-ELM's keypoint layer (32 random 1x1 colour
# filters) as the frozen trunk, then H-ELM 512 -> 1,024. probe_q_star.py (20,000 states): these
# features fit the exact Q* with 72.8% optimal actions held out, KP-ELM's keypoints and cosine
# units (target_reach_3links_kpelm) 68%. One bench, 5 seeds (recipes/README.md, Tier "hard"): held out
# 0.81 against KP-ELM's 0.70 and the DQN's 0.12, in ~87 s of training a run (KP-ELM ~96 s).
extends: target_reach_any_chelm
env_kwargs: {links: 3}
tags: [hard]
