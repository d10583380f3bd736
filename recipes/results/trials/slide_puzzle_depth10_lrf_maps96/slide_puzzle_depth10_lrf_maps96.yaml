# slide_puzzle_depth10_lrf with 96 maps (9,600 features) for 64 (6,400): more units lifted every
# other model on the puzzle (KP-ELM 1,024 -> 4,096, H-ELM 1,024 -> 4,096, the plain ELM 4,096 ->
# 8,192). 128 maps (12,800 features, 2,000-frame batches) was killed for memory beside it.
extends: slide_puzzle_depth10_lrf
model_kwargs: {num_maps: 96, filter_size: 5, pool_size: 3, pool_stride: 3}
buffer_size: 40000  # holds all 40,000 frames, as the recipe's 100,000 does (a smaller preallocated feature store)
