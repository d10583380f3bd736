"""The run folder of one training run: resolved config, logger, checkpoint and summary."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from torchrl.record.loggers import Logger

from torchrl_elm.checkpoint import save_checkpoint
from torchrl_elm.config import TrainConfig, save_config
from torchrl_elm.loggers import close_logger, make_logger


class RunFolder:
    """Where a run writes: ``config.yaml`` at the start, ``checkpoint.pt`` + ``summary.json`` at the end.

    Examples:
        >>> from torchrl_elm.config import load_config
        >>> run = RunFolder(load_config(out="/tmp/run-folder-doc", logger="none"))
        >>> sorted(p.name for p in run.path.iterdir())
        ['config.yaml']
    """

    def __init__(self, cfg: TrainConfig) -> None:
        self.path = cfg.output_dir()
        self.path.mkdir(parents=True, exist_ok=True)
        save_config(cfg, self.path / "config.yaml")
        self.logger: Logger | None = make_logger(cfg, self.path)

    def finish(self, checkpoint: dict[str, Any], summary: dict[str, Any]) -> Path:
        """Writes the checkpoint (atomically) and the summary, and closes the logger."""
        save_checkpoint(self.path, checkpoint)
        (self.path / "summary.json").write_text(json.dumps(summary, indent=2))
        close_logger(self.logger)
        return self.path
