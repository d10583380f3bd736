env: torchrl_elm/Maze-v0
model: kpelm
standardize: false
