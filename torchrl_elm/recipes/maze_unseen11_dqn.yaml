# DQN baseline of tier "hard" maze_unseen11, on the same settings as maze_unseen11_helm.
extends: maze_unseen7_dqn
env_kwargs: {size: 11, new_maze_each_episode: true}
image_size: 44
