extends: target_reach_any_helm
model: chelm
model_kwargs: {helm: {hidden_sizes: [512], num_features: 4096, scale_s: 10.0}}
