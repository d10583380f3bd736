# slide_puzzle_depth10_helm variants, seeds 3 and 4 (0 for the baseline too), 2026-12-23 03:35-04:20 UTC,
# two runs at a time. Each JSON: the run's summary, its periodic success curve and
# start_success_expected (recipes/start_success.py, 20,000 resets). The recipe as it was then
# (env_kwargs {min_scramble_depth: 1}) plus:
uniform_1-10: {}                                   # the recipe before full_depth_probability
no_stop: {stop_on_solve: false}
scrambles_1-12: {env_kwargs.scramble_depth: 12, eval_env_kwargs.scramble_depth: 10}
gamma0.9: {gamma: 0.9}
scrambles_5-10: {env_kwargs.min_scramble_depth: 5, stop_on_solve: false}
full_depth0.75: {env_kwargs.full_depth_probability: 0.75}  # run as a patched _draw_state, same draws
# full_depth_probability 0.5 (the recipe since): seeds 0-4 are the bench's runs,
# recipes/results/bench/puzzle_depth10/ (start_success/ holds their scores).
# Coverage (seed 4, uniform 1-10, stop_on_solve false; SlidePuzzleEnv._transition patched to count
# the training envs' visits): see coverage_s4.json.
# s0_elm_ridge1e-4.json: slide_puzzle_depth10_elm (half the walks full) with ridge 1e-4: held out
# 0.95, over every start 0.910 against 0.928 with the recipe's 1e-3 (its check_defaults seed 0).
