extends: target_reach_any_lrf
ridge: 1.0e-1
