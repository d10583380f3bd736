# Tier "default" with the plain ELM: sorting by SHAPE on object_sorting_shape_lrf's protocol and
# frames (each frame's colour distance from its median colour, median_color_distance), blurred by
# 1 pixel (blur_sigma), then 8,192 tanh random features. The exact Q* fitted by least squares
# (recipes/probe_q_star.py, 20,000 states): 45.6% optimal actions on grayscale frames (4,096
# units; the bare line held out -1.4), 75.1% on the distance map, 82.3% blurred by 1 pixel
# (0.7, 1.5, 2: 81.1%, 80.6%, 78.2%), 85.7% with 8,192 units (recipes/README.md, A silhouette for
# the global features). Its 8,192-wide per-action solves are most of a run's seconds.
extends: object_sorting_shape_lrf
model: elm
model_kwargs: {num_features: 8192}
blur_sigma: 1.0
