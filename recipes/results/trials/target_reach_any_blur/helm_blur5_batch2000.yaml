extends: target_reach_any_kpelm
model: helm
model_kwargs: {hidden_sizes: [512], num_features: 4096, scale_s: 10.0}
standardize: true
blur_sigma: 5.0
frames_per_batch: 2000
