# DQN baseline of tier "hard" maze_unseen7: maze_dqn (that task's sweep pick) on the same env
# settings, budget and protocol as maze_unseen7_helm. Not swept for unseen layouts: it keeps the
# 2,000-frame warm-up maze_dqn held when this tier's rows were measured.
extends: maze_dqn
init_random_frames: 2000
env_kwargs: {new_maze_each_episode: true}
tags: [hard]
frames: 20000
eval_interval: 2000
