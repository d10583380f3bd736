"""Test-session settings: one torch thread (OpenMP oversubscription on shared 2-core CI hosts
slows small ops 20-50x), offline W&B."""

from __future__ import annotations

import os

import torch

torch.set_num_threads(1)
os.environ.setdefault("WANDB_MODE", "offline")
