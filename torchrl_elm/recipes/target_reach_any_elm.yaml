# Tier "default" for the plain ELM: the arm at the env's own settings (any target, 24 joint steps,
# radius 0.1, 100 steps) on target_reach_any_kpelm's protocol, with 4,096 tanh random features of
# frames blurred by a Gaussian of 5 pixels (blur_sigma). Sharp frames give i.i.d. random weights
# a white-noise response to where the hand and the target are: the exact Q* fitted with 41%
# optimal actions (recipes/probe_q_star.py, 20,000 states), and the bare line held out 0.0.
# Blurred by 2, 3, 5, 8 pixels: 65%, 76%, 84%, 83% (89% with 40,000 states, 92% with 80,000).
# Trained so it learns most of the task, not to the bar: 1/5 seeds, held out 0.72 on average
# (0.74 on 100 episodes; recipes/README.md, Blurred frames); a longer schedule, larger batches or
# shorter training episodes did no better (seed 0), nor 30 fitted-Q rounds per solve or 8,192
# units; H-ELM so held out 0.7. The fit of every action's exact Q* with these features steers 0.66
# of episodes (probe_q_star.py --all-actions --episodes 100): the features, not fitted
# Q-iteration, fall short. Better-screening units need not train better: at input scale 2 (tanh,
# or cos) they steer 0.74-0.75 there, yet trained held out 0.57, 0.64 (tanh) and 0.38, 0.17
# (cos; seeds 0, 1) on 100 episodes against this recipe's 0.70, 0.79; tanh at 0.7 (screen 0.37)
# 0.58, 0.77 and at 0.5 (0.26) 0.47 (seed 0), so the scale stays 1. Not for bootstrapping: with
# every state and action covered (probe_q_star.py --bellman-rounds 60) cos at 2 steers 0.55, tanh
# at 1 0.47; what falls short with the narrower units is in training's replay and returns.
extends: target_reach_any_kpelm
model: elm
model_kwargs: {num_features: 4096}
standardize: true
blur_sigma: 5.0
