# target_reach_any_kpelm with a replay of 20,000 or 40,000 transitions for 100,000 (--set
# buffer_size=N): fitted Q-iteration steers better than the oracle's own targets by fitting the
# states its policy visits (recipes/README.md, What the probe measures) — does fitting only the
# recent policy's transitions help more? Seed 0 of each, and of the recipe beside them.
extends: target_reach_any_kpelm
buffer_size: 20000
