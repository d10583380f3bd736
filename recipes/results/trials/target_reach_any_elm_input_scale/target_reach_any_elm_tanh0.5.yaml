# target_reach_any_elm with its tanh units at input scale 0.5 (the recipe's 1): the probe's fit of
# every action's Q* steers 0.26 of episodes with them against 0.66 (recipes/README.md, What the
# probe measures).
extends: target_reach_any_elm
model_kwargs: {num_features: 4096, input_scale: 0.5}
