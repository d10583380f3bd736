"""The README's "Compose your own" block runs as written, so it cannot rot."""

from __future__ import annotations

import re
from pathlib import Path

import torch

README = Path(__file__).resolve().parents[1] / "README.md"


def compose_block() -> str:
    text = README.read_text()
    section = text.split("## Compose your own", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1, "the section must hold exactly one python block"
    return blocks[0]


def test_compose_your_own_block_is_short_and_runs(tmp_path, monkeypatch):
    code = compose_block()
    assert len(code.strip().splitlines()) <= 32
    monkeypatch.chdir(tmp_path)
    torch.manual_seed(0)  # the random policy draws from torch's RNG: unseeded, some runs never reach the goal
    namespace: dict = {}
    exec(compile(code, str(README), "exec"), namespace)
    # It trained: β moved off zero, the loss reported a finite TD error, the logger wrote a file.
    assert namespace["head"].beta.abs().sum() > 0
    assert namespace["metrics"]["td_error_rmse"].isfinite()
    assert list(tmp_path.glob("runs/compose/*/scalars/train/td_error_rmse.csv"))
