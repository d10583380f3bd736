# DQN baseline of tier "hard" target_reach_3links: target_reach_any_dqn (target_reach_dqn's sweep pick
# with the any-target protocol) on the same env settings, budget and protocol as
# target_reach_3links_kpelm. Not swept for 3 links.
extends: target_reach_any_dqn
env_kwargs: {links: 3}
tags: [hard]
