extends: slide_puzzle_depth10_helm
model: kpelm
model_kwargs: {num_maps: 16, filter_size: 1, temperature: 0.3, num_features: 2048, input_scale: 2.0}
standardize: false
