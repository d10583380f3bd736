#!/usr/bin/env bash
# The bare line of recipes/README.md's MiniGrid table, one (env, model, seed) per call, from the
# repository root (needs `pip install minigrid`); two calls at a time: `xargs -P 2 -n 3 run.sh`.
env=$1 model=$2 seed=$3
.venv/bin/torchrl-elm train --env "minigrid:$env" --from-pixels --model "$model" --seed "$seed" \
    --out "runs/minigrid/$env/${model}_s$seed" --set threads=1 --set progress=false
