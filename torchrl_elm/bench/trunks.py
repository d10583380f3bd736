"""Pre-trained CH-ELM trunks a recipe names: built before its runs, their seconds counted.

A CH-ELM recipe points ``model_kwargs.trunk`` at a weights file (``results/trunks/...``,
relative to the working directory the runs start in). When the file is missing it is built by
``recipes/pretrain_trunk.py``, which writes ``<file>.json`` with its wall time beside it; that
time is part of the recipe's time to threshold (BENCHMARKS.md: pre-training counts). A trunk
that is a DQN run folder (:mod:`torchrl_elm.dqn_trunk`) counts that run's training seconds.

Examples:
    >>> ensure_trunk(None, root=Path("."))
    0.0
"""

from __future__ import annotations

import json
import logging
import subprocess
import sys
from pathlib import Path

log = logging.getLogger(__name__)

PRETRAIN_SCRIPT = Path("recipes") / "pretrain_trunk.py"
"""The trunk builder, relative to the root the trunk paths are relative to."""


def ensure_trunk(trunk: str | None, *, root: Path) -> float:
    """Builds the trunk file if it is missing; returns its pre-training seconds.

    Args:
        trunk: the recipe's ``model_kwargs.trunk`` (None: no trunk, 0 s).
        root: the folder ``trunk`` and :data:`PRETRAIN_SCRIPT` are relative to (the runs' cwd).

    Returns:
        The seconds recorded in ``<trunk>.json`` (0.0 when there is no such record), or the
        ``train_seconds`` of a DQN run folder's ``summary.json``.

    Raises:
        FileNotFoundError: when the trunk is missing and so is the builder script, or when it is
            a run folder without a finished run.
        subprocess.CalledProcessError: when the builder fails.
    """
    if trunk is None:
        return 0.0
    path = Path(root) / trunk
    if path.is_dir():  # a DQN run: its training is the trunk's pre-training
        summary = path / "summary.json"
        if not summary.is_file():
            raise FileNotFoundError(f"trunk {trunk!r} is a folder without a finished run (no summary.json): "
                                    "train the DQN first")
        return float(json.loads(summary.read_text())["train_seconds"])
    if not path.is_file():
        script = Path(root) / PRETRAIN_SCRIPT
        if not script.is_file():
            raise FileNotFoundError(f"trunk {trunk!r} is missing and so is {script}, which builds it")
        log.info("pretraining %s (%s) ...", trunk, PRETRAIN_SCRIPT)
        subprocess.run([sys.executable, str(script), "--out", str(path)], cwd=root, check=True)
    meta = path.with_suffix(path.suffix + ".json")
    if meta.is_file():
        return float(json.loads(meta.read_text()).get("seconds", 0.0))
    return 0.0
