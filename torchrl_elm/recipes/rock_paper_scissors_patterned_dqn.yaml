# DQN baseline of tier "hard" rock_paper_scissors_patterned: rock_paper_scissors_dqn (that task's
# sweep pick) on the same env settings, 2 stacked grayscale frames, budget and protocol as
# rock_paper_scissors_patterned_lrf. Not swept for the patterned opponent: it keeps the warm-up and
# updates per batch the base held when its hard-tier row was measured (2,000 frames, 12 updates).
extends: rock_paper_scissors_dqn
init_random_frames: 2000
updates_per_batch: 12
env_kwargs: {opponent: patterned, pattern: [0, 0, 1, 2]}
tags: [hard]
frame_stack: 2
grayscale: true
frames: 20000
