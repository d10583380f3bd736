extends: maze_elm
model: kpelm
model_kwargs: {num_maps: 16, filter_size: 1, temperature: 0.3, num_features: 1024}
frames: 20000
