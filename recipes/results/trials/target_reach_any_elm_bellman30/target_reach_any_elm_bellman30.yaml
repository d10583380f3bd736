# target_reach_any_elm with 30 fitted-Q rounds per solve for 10: does a solve's Q nearer the
# fixed point of its data lift the arm's plain ELM?
extends: target_reach_any_elm
bellman_iterations: 30
