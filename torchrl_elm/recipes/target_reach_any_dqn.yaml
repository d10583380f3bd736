# DQN baseline of tier "default" target reach (any target, the env's own settings): target_reach_dqn
# (that task's sweep pick) on the same env settings, γ, exploration schedule, budget and protocol as target_reach_any_kpelm.
# Its own sweep (lr {5e-4, 1e-3} x network {small, default}, 50 updates per batch, 3 seeds;
# recipes/results/dqn_sweep/target_reach_any.md) solved no seed anywhere, every held-out return
# within noise of a random policy's, so it keeps this (cheaper) small network, and the 2,000-frame
# warm-up target_reach_dqn held when its rows (and the 3-link arm's) were measured.
extends: target_reach_dqn
init_random_frames: 2000
env_kwargs: {}
num_envs: 10  # as this task's ELM recipe: batched collection costs no frames
gamma: 0.95
eval_interval: 2000
eval_fresh_seeds: true  # every evaluation new starts: stop_streak's 3 passes are 3 independent tests
eps_frames: 40000
frames: 80000
