# DQN baseline of tier "hard" rock_paper_scissors_patterned: rock_paper_scissors_dqn (that task's
# sweep pick) on the same env settings, 2 stacked grayscale frames, budget and protocol as
# rock_paper_scissors_patterned_lrf. Not swept for the patterned opponent.
extends: rock_paper_scissors_dqn
env_kwargs: {opponent: patterned, pattern: [0, 0, 1, 2]}
tags: [hard]
frame_stack: 2
grayscale: true
frames: 20000
