# target_reach_any_lrf with advantage learning 0.7 (the recipe inherits 0.5): does a wider action
# gap one step from the goal, where the arm's failures are, lift the held-out success?
extends: target_reach_any_lrf
advantage_learning: 0.7
