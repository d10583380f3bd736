# Tier "default" for LRF-ELM: slide_puzzle_depth10_elm's protocol (the half-full start curriculum)
# with 64 random 5x5 filters (6,400 square-root pooled features, ridge 1e-3) and advantage
# learning 0.5 (since 2026-12-25: held out on 100 episodes 0.59 on average against 0.48 without,
# four seeds of five higher). It learns part of the task, not to the bar: 0/5 seeds, held out 0.62
# on average (recipes/README.md, Defaults without a config), where the bare line (no curriculum)
# held out 0.1. Its features fit the exact Q* of the scored boards with 100% optimal actions
# (recipes/probe_q_star.py); fitted Q-iteration with them stalls at 0.15-0.8 whatever else was
# tried: 32, 40 or 96 maps, ridge 1e-4, 3e-3, 2e-2 or 0.1, 15x15 filters, pooling windows of 9
# or 27, 80,000 frames, epsilon over 20,000 frames, 3 or 30 fitted-Q rounds per solve, the
# LS-DQN prior. With every sampled state's transition in the data (probe_q_star.py
# --bellman-rounds 30), fitted Q-iteration with these features steers 0.33 of episodes, the plain
# ELM's 0.82: bootstrapping with them, not the replay, falls short.
extends: slide_puzzle_depth10_elm
model: lrf
model_kwargs: {num_maps: 64, filter_size: 5, pool_size: 3, pool_stride: 3}
advantage_learning: 0.5
