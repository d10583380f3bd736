extends: target_reach_any_kpelm
model: elm
model_kwargs: {num_features: 4096}
standardize: true
blur_sigma: 5.0
env_kwargs: {max_episode_steps: 25}
eval_env_kwargs: {max_episode_steps: null}
