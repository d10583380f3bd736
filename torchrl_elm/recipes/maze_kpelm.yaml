# The maze with KP-ELM: maze_elm's protocol, keypoint features as target_reach_any_kpelm's (16 random
# colour filters of size 1, soft-argmax temperature 0.3, 1,024 cosine units at input scale 2) and no
# per-pixel standardisation. The bare defaults with standardised pixels and input scale 1 held out
# 0.72 and passed 2/5 seeds (4/5 on raw pixels, KP-ELM's default now); with standardisation and input
# scale 1 this protocol held out 0.5 and 0.65 (seeds 0, 1). These features fit the maze's exact Q*
# with 100% optimal actions (recipes/probe_q_star.py, 5,000 states).
extends: maze_elm
model: kpelm
model_kwargs: {num_maps: 16, filter_size: 1, temperature: 0.3, num_features: 1024, input_scale: 2.0}
standardize: false
