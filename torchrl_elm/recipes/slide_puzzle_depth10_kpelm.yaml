# Tier "default" with KP-ELM: slide_puzzle_depth10_helm's curriculum and protocol (scrambles of 1 to
# 10 moves, scored at 10), keypoints of 32 random 5x5 filters (soft-argmax temperature 0.5: where
# each tile's digit pattern is) and 8,192 cosine units at input scale 2, raw pixels, ridge 1e-3.
# These keypoints fit the exact Q* with 100% optimal actions at every distance from the goal
# (recipes/probe_q_star.py, 20,000 states; 16 colour filters at temperature 0.3: 94%, and 29% of
# the states 3-4 moves out). Seed 0, 40,000 frames, held-out success at depth 10: 0.1 with 1,024
# units and ridge 1e-4 (Q drifted to 3, above any return), 0.45 with ridge 1e-3, 0.7 with 2,048
# units (0.85 after 80,000 frames, periodic 0.65-0.9 from 40,000 on), 0.95 with 4,096. With half the
# walks full (seeds 0, 1) 4,096 units held 0.859, 0.812 over every scored start
# (recipes/start_success.py) and 8,192 hold 0.930, 0.904 (seeds 0-4: mean 0.891, 3/5 seeds at the
# 20-episode bar): more units lift it, still short of the bar. Input scale 3: mean 0.915, 3/5, two
# seeds lower and three higher, within the seeds' spread; ridge 3e-4 or 3e-3 and 3-step returns
# lowered the two failing seeds. Soft-argmax temperature 0.5 (sharper keypoints): 4/5 seeds, held
# out 0.94 on average against 0.90 at temperature 1.0 (recipes/README.md, footnote 4).
extends: slide_puzzle_depth10_helm
model: kpelm
model_kwargs: {num_maps: 32, filter_size: 5, temperature: 0.5, num_features: 8192, input_scale: 2.0}
standardize: false
ridge: 1.0e-3
