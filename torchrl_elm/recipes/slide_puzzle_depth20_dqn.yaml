# DQN baseline of tier "hard" slide_puzzle_depth20: slide_puzzle_dqn (that task's sweep pick) on
# the same env settings, budget and protocol as slide_puzzle_depth20_helm. Not swept for depth 20:
# it keeps the 2,000-frame warm-up slide_puzzle_dqn held when this tier's rows were measured.
extends: slide_puzzle_dqn
init_random_frames: 2000
env_kwargs: {scramble_depth: 20}
tags: [hard]
frames: 20000
eval_interval: 2000
