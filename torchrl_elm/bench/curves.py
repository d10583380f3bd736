"""``curves.png``: periodic greedy evaluations vs training seconds and frames, a row per task.

Every finished run's folder is read with :func:`torchrl_elm.plots.read_run`, labelled by its
model and shifted by its recipe's pre-training seconds (as in the table's time to threshold),
then drawn with :func:`torchrl_elm.plots.plot_panels`: one line per model with its min–max band
over seeds.

Examples:
    >>> write_curves(load_results("results/bench-maze"), "results/bench-maze/curves.png")  # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path
from typing import Any

from torchrl_elm.plots import Curve, plot_panels, read_run

log = logging.getLogger(__name__)


def task_curves(results: dict[str, Any]) -> dict[str, list[Curve]]:
    """``{task: curves}`` of the finished runs that logged evaluations (others are skipped, logged)."""
    pretrain = {r["name"]: r["pretrain_seconds"] for r in results["recipes"]}
    panels: dict[str, list[Curve]] = {}
    for run in results["runs"]:
        if run["status"] != "finished":
            continue
        try:
            curve = read_run(run["out"])
        except (OSError, ValueError) as err:
            log.warning("no curve for %s seed %s: %s", run["recipe"], run["seed"], err)
            continue
        shifted = dataclasses.replace(curve, label=run["model"], seconds=curve.seconds + pretrain[run["recipe"]])
        panels.setdefault(run["task"], []).append(shifted)
    return panels


def write_curves(results: dict[str, Any], out: str | Path) -> Path | None:
    """Writes the PNG; None (nothing written) when no run has evaluation logs."""
    panels = task_curves(results)
    return plot_panels(panels, out) if panels else None
