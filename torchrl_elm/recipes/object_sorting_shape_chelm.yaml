# Tier "default" with CH-ELM: sorting by SHAPE on object_sorting_shape_lrf's protocol, with the
# digits-pretrained trunk (RGB input, as it was trained) and 4,096 H-ELM features. Raw [0, 1]
# pixels, as the trunk saw them in its pre-training: with the per-pixel standardisation (CH-ELM's
# default) the same run sat at 6.9-7.7 held out from 12,500 frames to its whole 60,000 (seed 0),
# without it seed 0 passed at 8,500 frames and held out 8.4; 2,048 features passed later and held
# out less (seeds 0, 1: 7.9, 7.6; recipes/README.md, Full difficulty).
extends: object_sorting_shape_lrf
model: chelm
model_kwargs:
  trunk: trunks/digits_c16-32_32px.pt  # shipped beside the recipes (recipes/pretrain_trunk.py built it)
  helm: {hidden_sizes: [512], num_features: 4096, scale_s: 10.0}
grayscale: false  # the trunk was pre-trained on RGB images
median_color_distance: false  # RGB, not the LRF recipe's colour distances
standardize: false  # the trunk expects [0, 1] pixels
