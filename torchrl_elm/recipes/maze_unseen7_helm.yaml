# Tier "hard": a new 7 x 7 maze every episode (generalisation to unseen layouts), otherwise
# maze_helm. probe_q_star.py (20,000 states) puts the optimal-action rate of held-out states at
# 26% (1,024 features; LRF-ELM's 1,600: 28%) — about chance: random features of the image do not
# encode the shortest path through a layout they have not seen (recipes/README.md, *Full difficulty*).
extends: maze_helm
env_kwargs: {new_maze_each_episode: true}
tags: [hard]
frames: 20000
eval_interval: 2000  # the hard tier: failing episodes are long, evaluations costly
