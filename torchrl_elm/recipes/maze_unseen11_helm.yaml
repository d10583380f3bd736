# Tier "hard": a new 11 x 11 maze every episode, 44 px (4 pixels a cell), otherwise
# maze_unseen7_helm. probe_q_star.py (20,000 states): 25% optimal actions held out.
extends: maze_unseen7_helm
env_kwargs: {size: 11, new_maze_each_episode: true}
image_size: 44
