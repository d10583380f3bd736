# target_reach_any_elm with ridge 1e-4 (the recipe inherits 1e-3): H-ELM on the arm trained better
# with 1e-4 (seeds 0, 1); does the plain ELM?
extends: target_reach_any_elm
ridge: 1.0e-4
