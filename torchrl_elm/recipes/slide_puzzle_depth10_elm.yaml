# Tier "default" with the plain ELM: slide_puzzle_depth10_helm's curriculum and protocol, one random
# layer of 8,192 tanh units in place of the H-ELM autoencoder, ridge 1e-3. With 4,096 units (until
# 2026-12-24) 3/5 seeds on the half-full curriculum, 0.925 over every scored start on average
# (recipes/start_success.py; 5/5 on the uniform curriculum, 0.91 on 100 episodes either way); with
# 8,192 the same seeds hold 0.939-0.959 over every start, in about 1.7x the solve seconds. Input
# scale 0.5 / 2 (seed 3): 0.545 / 0.898 against 0.920. Ridge 1e-4 instead of 1e-3: 3/5 on the
# uniform curriculum (0.87 on 100). The same with LRF-ELM learns part of the task, not to the
# bar (slide_puzzle_depth10_lrf).
extends: slide_puzzle_depth10_helm
model: elm
model_kwargs: {num_features: 8192}
ridge: 1.0e-3
