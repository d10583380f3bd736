# Tier "default" for LRF-ELM: the arm at the env's own settings on target_reach_any_elm's protocol
# (frames blurred by 5 pixels, target_reach_any_kpelm's schedule) with 64 random 5x5 filters whose
# square-root pooling windows, 27 wide at stride 3, cover most of the frame (6,400 features), and a
# solve every 2,000 frames. With windows of 3 its Q is, away from the goal, a sum of a function of
# the arm and one of the target, a class whose best fit orders the actions at chance
# (recipes/probe_additive.py: 35.3% optimal actions on sharp frames); the square root of a sum over
# a window holding both is not: blurred, its features fit the exact Q* with 86.7% optimal actions
# against 72% with windows of 3 (recipes/probe_q_star.py, 20,000 states; 9x9 filters over windows
# of 9, 15, 21, 24: 76%, 81%, 83%, 84%). Ridge 1e-2 (since 2026-12-25): the pooled features vary
# ~9x as much over states as the plain ELM's (std 4.7 against 0.50), so 1e-3 regularised them as
# ~1e-5 would the ELM's; 1e-2 fits the same (86.4%) and trains better: on 100 held-out episodes
# every seed higher, 0.82 on average against 0.68 (0.1: no better on seeds 0 and 3). It learns
# most of the task, not to the bar: 2/5 seeds, held out 0.84 on average (0.39 with windows of 3),
# where the bare line (sharp frames) held out 0.0 (recipes/README.md, Defaults without a config).
# Advantage learning 0.7, and 176 maps at stride 5 (88.3% in the probe), trained no better.
extends: target_reach_any_elm
model: lrf
model_kwargs: {num_maps: 64, filter_size: 5, pool_size: 27, pool_stride: 3}
ridge: 1.0e-2
frames_per_batch: 2000
