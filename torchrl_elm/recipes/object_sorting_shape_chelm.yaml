# Tier "default" with CH-ELM: sorting by SHAPE on object_sorting_shape_lrf's protocol, with the
# digits-pretrained trunk (RGB input, as it was trained) and 4,096 H-ELM features, the H-ELM
# autoencoder fitted on 5,000 warm-up frames. Fitted on the 500 of the LRF recipe's warm-up the
# same encoder sat at 6.9-7.7 held out (seed 0, 12,500 to 50,500 frames) although it fits the
# exact Q* with 89% optimal actions when its autoencoder sees 20,000 frames (probe_q_star.py);
# with 5,000 seed 0 held out 8.9 and first passed at 13,000 frames (recipes/README.md).
extends: object_sorting_shape_lrf
model: chelm
model_kwargs:
  trunk: trunks/digits_c16-32_32px.pt  # shipped beside the recipes (recipes/pretrain_trunk.py built it)
  helm: {hidden_sizes: [512], num_features: 4096, scale_s: 10.0}
grayscale: false  # the trunk was pre-trained on RGB images
standardize: false  # the trunk expects [0, 1] pixels
init_random_frames: 5000
encoder_fit_frames: 5000
