# Tier "default" with H-ELM: sorting by SHAPE on object_sorting_shape_lrf's protocol and frames
# (each frame's colour distance from its median colour, median_color_distance: one channel where
# the object is bright whatever its colour, so a red star and a yellow one look the same to the
# autoencoder, which is linear in its input), H-ELM 512 -> 4,096. On grayscale frames the same
# features fit the exact Q* with 64.8% optimal actions (recipes/probe_q_star.py, 20,000 states)
# and the bare line held out -2.0; on the distance map 85.4% (89.1% with 8,192 features)
# (recipes/README.md, A silhouette for the global features).
extends: object_sorting_shape_lrf
model: helm
model_kwargs: {hidden_sizes: [512], num_features: 4096, scale_s: 10.0}
