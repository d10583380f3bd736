# Tier "default" with the plain ELM: slide_puzzle_depth10_helm's curriculum and protocol, one random
# layer of 4,096 units in place of the H-ELM autoencoder. 5 seeds (recipes/check_defaults.py,
# 2026-12-20): every seed passed a periodic evaluation (median 28,000 frames) and ran the 40,000;
# held out 0.88 on 20 episodes (3/5 seeds at 0.9) and 0.87 on 100 (0.89, 0.81, 0.89, 0.90, 0.86),
# against the H-ELM recipe's 0.89 and the bare defaults' 0.3 (seed 0). The same with LRF-ELM
# (40 maps, 4,000 features) held out 0.5 (seed 0), so the tier has no LRF recipe.
extends: slide_puzzle_depth10_helm
model: elm
model_kwargs: {num_features: 4096}
