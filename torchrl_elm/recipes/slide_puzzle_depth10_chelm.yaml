# Tier "default" with CH-ELM: slide_puzzle_depth10_helm's curriculum (scrambles of 1 to 10 moves,
# half of them 10) and protocol, with CH-ELM's default random conv trunk in front of the same
# H-ELM (512 -> 4,096, scale_s 10) on standardised pixels. On the uniform curriculum the same model
# held out 0.95 and 0.75 (seeds 0, 1; recipes/results/trials/slide_puzzle_depth10_chelm_random_trunk/);
# with half the walks full, 5 seeds (recipes/check_defaults.py): 4/5, held out 0.95, 0.9, 0.95,
# 0.95, 0.85, on 100 episodes mean 0.94, over every scored start (recipes/start_success.py) mean
# 0.931 — below H-ELM alone (0.951), above the plain ELM (0.925). The digits-pretrained trunk
# on raw pixels held out 0.75 (seed 0, uniform curriculum), though its features fit the exact Q*
# with 97.6% optimal actions (recipes/results/probes/slide_puzzle_depth10_as_chelm.json).
extends: slide_puzzle_depth10_helm
model: chelm
model_kwargs:
  helm: {hidden_sizes: [512], num_features: 4096, scale_s: 10.0}
