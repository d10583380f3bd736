# DQN baseline of tier "default" slide_puzzle_depth10: slide_puzzle_dqn (the maze sweep's pick)
# on the same start curriculum, evaluation setting, budget and protocol as slide_puzzle_depth10_helm.
extends: slide_puzzle_dqn
env_kwargs: {min_scramble_depth: 1, full_depth_probability: 0.5}
eval_env_kwargs: {min_scramble_depth: null, full_depth_probability: 0.0}
frames: 40000
eval_fresh_seeds: true  # every evaluation new starts: stop_streak's 3 passes are 3 independent tests
