# DQN baseline of tier "hard" maze_unseen7: maze_dqn (that task's sweep pick) on the same env
# settings, budget and protocol as maze_unseen7_helm. Not swept for unseen layouts.
extends: maze_dqn
env_kwargs: {new_maze_each_episode: true}
tags: [hard]
frames: 20000
eval_interval: 2000
