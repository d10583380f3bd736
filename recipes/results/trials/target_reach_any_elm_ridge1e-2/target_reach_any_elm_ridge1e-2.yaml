extends: target_reach_any_elm
ridge: 1.0e-2
