# DQN baseline of tier "hard" target_reach_3links: target_reach_dqn (that task's sweep pick) on
# the same env settings, budget and protocol as target_reach_3links_lrf. Not swept for 3 links.
extends: target_reach_dqn
env_kwargs: {links: 3}
tags: [hard]
frames: 20000
eval_interval: 2000
