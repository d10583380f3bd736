extends: target_reach_any_helm
frames_per_batch: 1000
