"""``curves.png``: periodic greedy evaluations vs training seconds and frames, a row per task.

Each finished run's evaluations are read from its folder once, when it finishes
(:func:`curve_record`, with :func:`torchrl_elm.plots.read_run`), and kept in its ``results.json``
record, so the figure is a function of ``results.json`` alone and outlives the run folders
(:func:`torchrl_elm.bench.runner.record_missing_curves` fills in records written before curves
were kept, from their folders where those are still there). Each curve is labelled by its model
and shifted by its recipe's pre-training seconds (as in the table's time to threshold), then
drawn with :func:`torchrl_elm.plots.plot_panels`: one line per model with its min–max band over
seeds.

Examples:
    >>> record = {"frames": [100, 200], "seconds": [0.5, 1.0], "metrics": {"return_mean": [1.0, 3.0]}}
    >>> stored_curve(record, "elm").metrics["return_mean"].tolist()
    [1.0, 3.0]
    >>> write_curves(load_results("results/bench-maze"), "results/bench-maze/curves.png")  # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path
from typing import Any

import numpy as np

from torchrl_elm.plots import Curve, plot_panels, read_run

log = logging.getLogger(__name__)


def curve_record(run_dir: str | Path) -> dict[str, Any] | None:
    """A run folder's evaluations as a ``results.json`` record keeps them (None, logged, if it has none).

    ``{"frames": [...], "seconds": [...], "metrics": {"return_mean": [...], ...}}``: what
    :func:`stored_curve` turns back into a :class:`~torchrl_elm.plots.Curve`.
    """
    try:
        curve = read_run(run_dir)
    except (OSError, ValueError) as err:
        log.warning("no evaluation curve in %s: %s", run_dir, err)
        return None
    return {"frames": curve.frames.tolist(), "seconds": curve.seconds.tolist(),
            "metrics": {name: values.tolist() for name, values in curve.metrics.items()}}


def stored_curve(record: dict[str, Any], label: str) -> Curve:
    """The :class:`~torchrl_elm.plots.Curve` of a :func:`curve_record` dict."""
    metrics = {name: np.asarray(values, dtype=np.float64) for name, values in record["metrics"].items()}
    return Curve(label, np.asarray(record["frames"], dtype=np.float64), np.asarray(record["seconds"], dtype=np.float64),
                 metrics)


def task_curves(results: dict[str, Any]) -> dict[str, list[Curve]]:
    """``{task: curves}`` of the finished runs whose records hold a curve (others are skipped, logged)."""
    pretrain = {r["name"]: r["pretrain_seconds"] for r in results["recipes"]}
    panels: dict[str, list[Curve]] = {}
    for run in results["runs"]:
        if run["status"] != "finished":
            continue
        if run.get("curve") is None:
            log.warning("no curve for %s seed %s: its record has none", run["recipe"], run["seed"])
            continue
        curve = stored_curve(run["curve"], run["model"])
        shifted = dataclasses.replace(curve, seconds=curve.seconds + pretrain[run["recipe"]])
        panels.setdefault(run["task"], []).append(shifted)
    return panels


def write_curves(results: dict[str, Any], out: str | Path) -> Path | None:
    """Writes the PNG; None (nothing written) when no run has evaluation logs."""
    panels = task_curves(results)
    return plot_panels(panels, out) if panels else None
