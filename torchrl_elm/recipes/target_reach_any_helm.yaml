# Tier "default" for H-ELM: the arm at the env's own settings on target_reach_any_elm's protocol
# (frames blurred by 5 pixels, target_reach_any_kpelm's schedule) with H-ELM 512 → 4,096
# (scale_s 10) and a solve every 2,000 frames (half the plain ELM recipe's solves). On sharp
# frames its features fit the exact Q* with 45% optimal actions and the bare line held out 0.0;
# blurred, 83% (recipes/probe_q_star.py, 20,000 states; recipes/README.md, Blurred frames).
# Trained so: 0/5 seeds, held out 0.56 on average (20 and 100 episodes), against the plain
# ELM recipe's 0.72 — part of the task learnt, the bar (0.9) not reached. A solve every 1,000
# frames held out the same on 100 episodes (seeds 0 and 1: 0.62, 0.54 against 0.61, 0.55), and
# ridge 1e-4 over 5 seeds 0.58 against 0.56 (1e-2, 1e-5 worse on seed 0).
extends: target_reach_any_kpelm
model: helm
model_kwargs: {hidden_sizes: [512], num_features: 4096, scale_s: 10.0}
standardize: true
blur_sigma: 5.0
frames_per_batch: 2000
