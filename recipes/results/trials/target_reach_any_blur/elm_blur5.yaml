extends: target_reach_any_kpelm
model: elm
model_kwargs: {num_features: 4096}
standardize: true
blur_sigma: 5.0
