extends: slide_puzzle_depth10_helm
model: chelm
model_kwargs:
  trunk: trunks/digits_c16-32_32px.pt
  helm: {hidden_sizes: [512], num_features: 4096, scale_s: 10.0}
standardize: false
frames: 80000
