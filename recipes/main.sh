#!/usr/bin/env bash
# The README's main job: set up .venv on first use, then train the default recipe
# (maze navigation from pixels with H-ELM features and a closed-form Q-head). No network, no GPU.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/torchrl-elm ] || bash .ci/setup
exec .venv/bin/torchrl-elm train --config maze_helm --out runs/maze_helm "$@"
