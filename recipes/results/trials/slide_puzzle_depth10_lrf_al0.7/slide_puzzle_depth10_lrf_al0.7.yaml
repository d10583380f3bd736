# slide_puzzle_depth10_lrf with advantage learning 0.7 (the recipe's 0.5 lifted it from 0.48 to
# 0.59 on 100 episodes): does a wider gap lift it further?
extends: slide_puzzle_depth10_lrf
advantage_learning: 0.7
