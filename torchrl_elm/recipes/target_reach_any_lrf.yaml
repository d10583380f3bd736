# Tier "default" for LRF-ELM: the arm at the env's own settings on target_reach_any_elm's protocol
# (frames blurred by 5 pixels, target_reach_any_kpelm's schedule) with 64 random 9x9 filters
# (4,096 square-root pooled features) and a solve every 2,000 frames. It learns part of the task,
# not to the bar: 0/5 seeds, held out 0.39 on average, where the bare line (sharp frames) held out
# 0.0 and a uniformly random policy succeeds in 0.18 (recipes/README.md, Defaults without a
# config). On sharp frames its Q is, away from the goal, a sum of a function of the arm and one of
# the target, a class whose best fit orders the actions at chance (recipes/probe_additive.py:
# 35.3% optimal actions); blurred, its features fit the exact Q* with 72% (recipes/probe_q_star.py,
# 20,000 states; 32 maps of 5x5: 71%, 64 of 15x15: 68%).
extends: target_reach_any_elm
model: lrf
model_kwargs: {num_maps: 64, filter_size: 9, pool_size: 3, pool_stride: 3}
frames_per_batch: 2000
