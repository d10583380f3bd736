extends: slide_puzzle_depth10_lrf
ridge: 0.1
