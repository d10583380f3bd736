# Rock-paper-scissors with KP-ELM: rock_paper_scissors_lrf's protocol, keypoints of 32 random 5x5
# filters (the arm's 1x1 colour filters find where colours are, not what shape the hand makes),
# soft-argmax temperature 1.0, 1,024 cosine units at input scale 2, raw pixels. Fitted to the
# exact Q* (recipes/probe_q_star.py, 20,000 states) these keypoints pick the winning gesture in 95%
# of held-out states, against 72% for 16 colour filters at temperature 0.3 (the bare defaults,
# held out 7.5), 80% for those at 1.0, 92% for 32 3x3 filters and 94% for 64 5x5 filters; 2,048
# cosine units fit 97% but held out no better in training (seeds 0-4: 9.42 against 9.50).
extends: rock_paper_scissors_lrf
model: kpelm
model_kwargs: {num_maps: 32, filter_size: 5, temperature: 1.0, num_features: 1024, input_scale: 2.0}
standardize: false
