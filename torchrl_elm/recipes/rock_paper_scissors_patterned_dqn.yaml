# DQN baseline of tier "hard" rock_paper_scissors_patterned: rock_paper_scissors_dqn (that task's
# sweep pick: a 260-frame warm-up, 50 updates per batch) on the same env settings, 2 stacked
# grayscale frames, budget and protocol as rock_paper_scissors_patterned_lrf. Not swept for the
# patterned opponent; until 2026-12-24 it kept the 2,000-frame warm-up and 12 updates its base held
# when this row was first measured, and reached the threshold in 3/5 seeds at a median 33.7 s.
extends: rock_paper_scissors_dqn
env_kwargs: {opponent: patterned, pattern: [0, 0, 1, 2]}
tags: [hard]
frame_stack: 2
grayscale: true
frames: 20000
