# Tier "default": the arm at the env's own settings — any target (a random grid configuration's
# hand position every episode), 24 joint steps, a success radius of 0.1, 100-step episodes (a
# uniformly random policy succeeds in 18%). H-ELM and LRF-ELM features fit the exact Q* with 39% and
# 41% optimal actions (recipes/probe_q_star.py, 20,000 states); KP-ELM's keypoints (where 16 random
# colour filters respond most) with 1,024 cosine units fit it with 84% (86% at input scale 2). 3-step returns (the reward
# is up to 24 moves away; 1-step targets reached the same periodic success ~30,000 frames later),
# ε decaying over 40,000 frames (over 10,000: held out 0.68 on 100 episodes against 0.75), ridge
# 1e-3 (1e-4 diverged), γ 0.95 (0.8 leaves far states' values too small to order), 80,000 frames
# (recipes/README.md, Full difficulty). The cosine layer's input scale 2 and advantage learning 0.5
# (the action gap one step from the goal, where most failures are): 4/5 seeds in the bench against
# 3/5, held out on 100 episodes 0.85 on average against 0.76 with neither. Soft-argmax temperature
# 1.0 (was 0.3): smoother keypoints fit the exact Q* with 88.6% optimal actions against 86.3%, and
# held out on 100 episodes 0.89 on average against 0.85 (seeds 0-4, recipes/results/trials/).
env: torchrl_elm/TargetReach-v0
env_kwargs: {}
image_size: 32
model: kpelm
model_kwargs: {num_maps: 16, filter_size: 1, temperature: 1.0, num_features: 1024, input_scale: 2.0}
advantage_learning: 0.5
standardize: false  # per-pixel standardisation rescales colours by how often a pixel is covered
ridge: 1.0e-3
n_steps: 3
frames_per_batch: 1000
num_envs: 10
bellman_iterations: 10
init_random_frames: 2000
encoder_fit_frames: 2000
eval_interval: 2000
eval_first: 250  # geometric start, the same for every model of the task (BENCHMARKS.md)
eval_episodes: 20
eval_fresh_seeds: true  # every evaluation new starts: stop_streak's 3 passes are 3 independent tests
stop_on_solve: true
stop_streak: 3
gamma: 0.95
frames: 80000
eps_frames: 40000
