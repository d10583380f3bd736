extends: slide_puzzle_depth10_elm
model: lrf
model_kwargs: {num_maps: 64, filter_size: 5, pool_size: 3, pool_stride: 3}
env_kwargs: {min_scramble_depth: 1, full_depth_probability: 0.0}
