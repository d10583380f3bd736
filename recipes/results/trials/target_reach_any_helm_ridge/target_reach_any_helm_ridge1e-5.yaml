# target_reach_any_helm with ridge 1e-5 (the recipe inherits 1e-3): H-ELM's features fit the exact Q*
# as the plain ELM's do (82.6% against 83.8%) yet train to 0.56 against 0.72: is it the ridge?
extends: target_reach_any_helm
ridge: 1.0e-5
