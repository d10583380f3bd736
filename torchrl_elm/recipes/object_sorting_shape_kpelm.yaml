# Tier "default" with KP-ELM: sorting by SHAPE on object_sorting_shape_lrf's protocol and frames
# (each frame's colour distance from its median colour, median_color_distance), the keypoints of
# 32 random 5x5 filters (soft-argmax temperature 1.0, as the rock-paper-scissors recipe's), then
# 4,096 cosine units. On grayscale frames the filters' keypoints say where brightness is, which
# flips with the object's colour: they fit the exact Q* with 60.0% optimal actions
# (recipes/probe_q_star.py, 20,000 states, 1,024 units); on the distance map 86.8%, 92.5% with
# 4,096 units (recipes/README.md, A silhouette for the global features).
extends: object_sorting_shape_lrf
model: kpelm
model_kwargs: {num_maps: 32, filter_size: 5, temperature: 1.0, num_features: 4096, input_scale: 2.0}
standardize: false  # KP-ELM's default: the keypoints are standardised, the pixels need not be
