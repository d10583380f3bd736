# target_reach_any_elm with random Fourier features (cos units) at input scale 2: the probe's fit
# of every action's Q* steers 0.75 of episodes with them against 0.66 with the recipe's tanh at
# input scale 1 (recipes/README.md, What the probe measures).
extends: target_reach_any_elm
model_kwargs: {num_features: 4096, activation: cos, input_scale: 2.0}
