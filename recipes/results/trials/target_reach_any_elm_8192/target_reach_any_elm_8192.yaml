# target_reach_any_elm with 8,192 units and a solve every 2,000 frames: the probe's fit of every
# action's Q* steers 0.79 of episodes with 8,192 units against 0.66 with 4,096
# (recipes/README.md, What the probe measures).
extends: target_reach_any_elm
model_kwargs: {num_features: 8192}
frames_per_batch: 2000
