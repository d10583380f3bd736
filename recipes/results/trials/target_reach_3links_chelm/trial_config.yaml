extends: target_reach_any_chelm
env_kwargs: {links: 3}
tags: [hard]
