# Tier "default" for CH-ELM: the arm at the env's own settings on target_reach_any_kpelm's protocol,
# with KP-ELM's keypoint layer as the frozen trunk (model_kwargs.keypoints: where 32 random 1x1
# colour filters respond most, (x, y) of each and of its negative) feeding H-ELM 512 -> 1,024
# (scale_s 10), raw pixels, ridge 1e-4. The conv trunks cannot place the hand and the target: the
# digits trunk's features fit the exact Q* with 46% optimal actions, the random conv trunk's
# on blurred frames 80%; keypoints then H-ELM 90% (recipes/probe_q_star.py, 20,000 states; without
# the sparse autoencoder, the random tanh layer alone on the keypoints, 45%). Ridge 1e-4, 32 maps
# and a solve every 2,000 frames each lifted the mean held-out success of seeds 0 and 1 over 1e-3,
# 16 maps and 1,000 (by 0.035-0.06 on 100 episodes); together:
# 5 seeds 4/5, 0.89 on 100 episodes on average (recipes/README.md, CH-ELM on keypoints).
extends: target_reach_any_kpelm
model: chelm
model_kwargs:
  keypoints: {num_maps: 32, filter_size: 1, temperature: 1.0}
  helm: {hidden_sizes: [512], num_features: 1024, scale_s: 10.0}
ridge: 1.0e-4
frames_per_batch: 2000
