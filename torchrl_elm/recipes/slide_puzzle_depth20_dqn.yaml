# DQN baseline of tier "hard" slide_puzzle_depth20: slide_puzzle_dqn (that task's sweep pick) on
# the same env settings, budget and protocol as slide_puzzle_depth20_helm. Not swept for depth 20.
extends: slide_puzzle_dqn
env_kwargs: {scramble_depth: 20}
tags: [hard]
frames: 20000
eval_interval: 2000
