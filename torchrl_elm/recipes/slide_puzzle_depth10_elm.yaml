# Tier "default" with the plain ELM: slide_puzzle_depth10_helm's curriculum and protocol, one random
# layer of 4,096 units in place of the H-ELM autoencoder, ridge 1e-3. 5 seeds (2026-12-20): 4/5
# passed, held out 0.9, 0.85, 1.0, 0.95, 0.9 on 20 episodes and 0.91, 0.94, 0.92, 0.87, 0.88 on
# 100 (mean 0.90), median 24,000 frames to threshold; with the H-ELM recipe's ridge 1e-4 3/5
# (0.9, 0.8, 0.95, 0.95, 0.8; 0.87 on 100), against the H-ELM recipe's 0.89 and the bare
# defaults' 0.3 (seed 0). The same with LRF-ELM (40 maps, 4,000 features) held out 0.5 (seed 0),
# so the tier has no LRF recipe.
extends: slide_puzzle_depth10_helm
model: elm
model_kwargs: {num_features: 4096}
ridge: 1.0e-3
