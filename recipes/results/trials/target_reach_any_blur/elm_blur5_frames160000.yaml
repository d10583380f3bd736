extends: target_reach_any_kpelm
model: elm
model_kwargs: {num_features: 4096}
standardize: true
blur_sigma: 5.0
frames: 160000
frames_per_batch: 4000
eps_frames: 80000
