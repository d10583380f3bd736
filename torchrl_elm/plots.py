"""Learning curves from run folders: evaluation return (and success rate) vs frames and seconds.

A run folder is what ``torchrl-elm train --out DIR`` writes with the (default) CSV logger:
``DIR/config.yaml`` and TorchRL ``CSVLogger`` files, one per scalar, ``step,value`` rows with
step = environment frames, under ``DIR/logs/<name>/scalars/``. This module reads the periodic
greedy evaluations ``eval/return_mean.csv`` (and ``eval/success_rate.csv`` where the env reports
success) and the training wall-clock ``time/train_seconds.csv`` at the same frame counts
(evaluation episodes excluded, as in ``summary.json``'s ``solve_seconds``).

Runs that share a label (``"<env> / <model>"`` from their ``config.yaml``: seeds of one recipe)
are drawn as their mean with a min–max band. Runs evaluate at different frames and, above all,
seconds, and stop at different points (``stop_on_solve``), so the curves are first put on the
union of their x values: each run holds its latest evaluation (a run that stopped keeps its last
value; before its first evaluation it does not count).

:func:`read_run` parses one folder into a :class:`Curve`; :func:`plot_curves` draws any curves
(e.g. a baseline's, built by hand) into a PNG, :func:`plot_panels` one row of them per task
(``torchrl-elm bench``); :func:`plot_runs` is :func:`read_run` and :func:`plot_curves`, for
``torchrl-elm plot``. matplotlib is the ``plots`` extra.

Examples:
    >>> curve = Curve("toy / elm", frames=np.array([100, 200]), seconds=np.array([0.5, 1.0]),
    ...               metrics={"return_mean": np.array([1.0, 3.0])})
    >>> grid, mean, low, high = mean_band([curve, curve], "frames", "return_mean")
    >>> grid.tolist(), mean.tolist()
    ([100.0, 200.0], [1.0, 3.0])
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import yaml

XAxis = Literal["frames", "seconds"]
X_CHOICES = ("frames", "seconds", "both")
METRICS = {"return_mean": "eval return (mean over episodes)", "success_rate": "eval success rate"}
"""The evaluation scalars read from ``eval/<name>.csv`` and their axis labels, in row order."""
_X_LABELS = {"frames": "environment frames", "seconds": "training wall-clock seconds (log scale)"}


@dataclass(frozen=True, eq=False)
class Curve:
    """One run's evaluation curve.

    Args:
        label: runs with the same label are averaged together (``"<env> / <model>"``).
        frames: environment frames at each evaluation, increasing.
        seconds: training wall-clock seconds at those evaluations.
        metrics: ``{name: values}``, one value per evaluation (``"return_mean"``, optionally
            ``"success_rate"``; other names are plotted under their own name).
        run: the run folder it came from, if any.
    """

    label: str
    frames: np.ndarray
    seconds: np.ndarray
    metrics: Mapping[str, np.ndarray]
    run: Path | None = None

    def __post_init__(self) -> None:
        n = len(self.frames)
        if n == 0:
            raise ValueError(f"curve {self.label!r} has no evaluations")
        lengths = {"seconds": len(self.seconds), **{k: len(v) for k, v in self.metrics.items()}}
        bad = {k: m for k, m in lengths.items() if m != n}
        if bad:
            raise ValueError(f"curve {self.label!r} needs one value per evaluation ({n}), got lengths {bad}")


def _read_scalar(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(steps, values)`` of a TorchRL CSVLogger file (``step,value`` rows, no header)."""
    rows = [line.split(",") for line in path.read_text().splitlines() if line.strip()]
    try:
        data = np.array(rows, dtype=np.float64).reshape(-1, 2)
    except ValueError as err:
        raise ValueError(f"{path} is not a CSVLogger file of step,value rows: {err}") from None
    return data[:, 0], data[:, 1]


def _scalars_dir(run: Path) -> Path:
    """``run/logs/<name>/scalars``: the one named after the folder, else the only one."""
    named = run / "logs" / run.name / "scalars"
    found = [named] if named.is_dir() else sorted((run / "logs").glob("*/scalars"))
    if len(found) != 1:
        raise ValueError(
            f"{run} has no evaluation logs: expected one CSV logger folder logs/*/scalars "
            f"(train with --logger csv), found {len(found)}"
        )
    if not (found[0] / "eval" / "return_mean.csv").is_file():
        raise ValueError(
            f"{run} has no evaluation logs: no eval/return_mean.csv in {found[0]} "
            "(no periodic evaluation ran: is eval_interval below frames?)"
        )
    return found[0]


def read_run(run_dir: str | Path) -> Curve:
    """Reads a run folder's periodic evaluations.

    Args:
        run_dir: a folder written by ``torchrl-elm train --out DIR`` with the CSV logger.

    Returns:
        The run's :class:`Curve`, labelled ``"<env> / <model>"`` from its ``config.yaml``.

    Raises:
        FileNotFoundError: if ``run_dir`` does not exist.
        ValueError: if it is not a run folder (no ``config.yaml`` with ``env`` and ``model``) or
            has no evaluation or ``time/train_seconds`` logs.
    """
    run = Path(run_dir)
    if not run.is_dir():
        raise FileNotFoundError(f"no such run folder: {run}")
    config = run / "config.yaml"
    cfg = yaml.safe_load(config.read_text()) if config.is_file() else None
    if not isinstance(cfg, dict) or not {"env", "model"} <= cfg.keys():
        raise ValueError(
            f"{run} is not a run folder: no config.yaml with env and model (what `torchrl-elm train --out DIR` writes)"
        )
    scalars = _scalars_dir(run)
    frames, returns = _read_scalar(scalars / "eval" / "return_mean.csv")
    metrics = {"return_mean": returns}
    for name in list(METRICS)[1:]:
        path = scalars / "eval" / f"{name}.csv"
        if path.is_file():
            steps, values = _read_scalar(path)
            metrics[name] = np.interp(frames, steps, values)
    clock = scalars / "time" / "train_seconds.csv"
    if not clock.is_file():
        raise ValueError(f"{run} has no time/train_seconds log under {scalars}")
    steps, seconds = _read_scalar(clock)
    # logged every batch, just before that batch's evaluation: read at the evaluation's frames
    return Curve(f"{cfg['env']} / {cfg['model']}", frames, np.interp(frames, steps, seconds), metrics, run)


def mean_band(curves: Sequence[Curve], x: XAxis, metric: str) -> tuple[np.ndarray, ...]:
    """Mean and min–max of ``metric`` over ``curves`` on the union of their ``x`` values.

    Each curve holds its latest evaluation at every grid point from its first evaluation on
    (after its last one, its last value); before its first evaluation it is left out.

    Args:
        curves: curves that carry ``metric``.
        x: ``"frames"`` or ``"seconds"``.
        metric: a key of the curves' ``metrics``.

    Returns:
        ``(grid, mean, low, high)``, four arrays of the grid's length.

    Raises:
        ValueError: for an unknown ``x`` or no curves.
    """
    if x not in ("frames", "seconds"):
        raise ValueError(f"x must be 'frames' or 'seconds', got {x!r}")
    if not curves:
        raise ValueError(f"no curves with {metric!r} to average")
    grid = np.unique(np.concatenate([getattr(c, x) for c in curves])).astype(np.float64)
    held = np.full((len(curves), len(grid)), np.nan)
    for row, curve in zip(held, curves, strict=True):
        xs = getattr(curve, x)
        order = np.argsort(xs, kind="stable")
        index = np.searchsorted(xs[order], grid, side="right") - 1
        row[index >= 0] = np.asarray(curve.metrics[metric])[order][index[index >= 0]]
    return grid, np.nanmean(held, 0), np.nanmin(held, 0), np.nanmax(held, 0)


def _metric_names(curves: Sequence[Curve]) -> list[str]:
    names = [m for m in METRICS if any(m in c.metrics for c in curves)]
    return names + sorted({m for c in curves for m in c.metrics} - set(names))


def _groups(curves: Sequence[Curve]) -> dict[str, list[Curve]]:
    groups: dict[str, list[Curve]] = {}
    for curve in curves:
        groups.setdefault(curve.label, []).append(curve)
    return groups


def _draw(ax, groups: Mapping[str, Sequence[Curve]], axis: XAxis, metric: str, title: str | None = None,
          colors: Mapping[str, str] | None = None) -> None:
    """One panel: every group's mean curve of ``metric`` vs ``axis`` with its min–max band.

    ``colors`` maps labels to colours (the same model, the same colour in every panel); by default
    the groups take the colour cycle in order.
    """
    for index, (label, members) in enumerate(groups.items()):
        members = [c for c in members if metric in c.metrics]
        if not members:
            continue
        color = colors[label] if colors else f"C{index}"
        xs, mean, low, high = mean_band(members, axis, metric)
        ax.plot(xs, mean, drawstyle="steps-post", marker=".", color=color,
                label=f"{label} ({len(members)} run{'s' * (len(members) > 1)})")
        ax.fill_between(xs, low, high, step="post", alpha=0.2, color=color, linewidth=0)
    if axis == "seconds":
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(_decimal_log_formatter(labelOnlyBase=False))
        ax.xaxis.set_minor_formatter(_decimal_log_formatter(labelOnlyBase=False, minor_thresholds=(2, 0.5)))
    ax.set_xlabel(_X_LABELS[axis])
    ax.set_ylabel(METRICS.get(metric, metric))
    if title is not None:
        ax.set_title(title, fontsize="medium")
    ax.grid(alpha=0.3)


def _decimal_log_formatter(**kwargs):
    """matplotlib's ``LogFormatter`` (which ticks it labels) writing each label as ``%g``: 0.2, not
    2e-01, so the labels of a run under a second do not run into each other."""
    from matplotlib.ticker import LogFormatter

    class DecimalLogFormatter(LogFormatter):
        def _num_to_string(self, x, vmin, vmax):
            return f"{x:g}"

    return DecimalLogFormatter(**kwargs)


def _figure(n_rows: int, n_cols: int):
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise ImportError("plotting needs matplotlib: pip install 'torchrl_elm[plots]'") from None
    fig = Figure(figsize=(5.5 * n_cols, 3.4 * n_rows), layout="constrained")
    return fig, fig.subplots(n_rows, n_cols, squeeze=False)


def _x_axes(x: str) -> list[XAxis]:
    if x not in X_CHOICES:
        raise ValueError(f"x must be one of {X_CHOICES}, got {x!r}")
    return ["frames", "seconds"] if x == "both" else [x]  # type: ignore[list-item]


def _save(fig, out: str | Path) -> Path:
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path


def plot_curves(curves: Sequence[Curve], out: str | Path, x: str = "both") -> Path:
    """Draws mean curves with min–max bands, one colour per label, into a PNG.

    One row per metric present (return, then success rate), one column per x axis (frames;
    seconds on a log scale). Uses matplotlib's Agg canvas without touching pyplot's backend.

    Args:
        curves: the curves, e.g. from :func:`read_run`; same label = same group.
        out: the PNG path (parent folders are created).
        x: ``"frames"``, ``"seconds"`` or ``"both"``.

    Returns:
        The written path.

    Raises:
        ValueError: for an unknown ``x`` or no curves.
        ImportError: without matplotlib, naming the ``plots`` extra.
    """
    axes_x = _x_axes(x)
    if not curves:
        raise ValueError("no curves to plot")
    names = _metric_names(curves)
    groups = _groups(curves)
    fig, axes = _figure(len(names), len(axes_x))
    for row, metric in zip(axes, names, strict=True):
        for ax, axis in zip(row, axes_x, strict=True):
            _draw(ax, groups, axis, metric)
    axes[0][0].legend(fontsize="small", title="mean, min–max band")
    return _save(fig, out)


def plot_panels(panels: Mapping[str, Sequence[Curve]], out: str | Path, x: str = "both") -> Path:
    """One row of panels per title (e.g. a task): every metric present × every x axis.

    Args:
        panels: ``{row title: curves}``; within a row, curves with the same label are averaged.
        out: the PNG path (parent folders are created).
        x: ``"frames"``, ``"seconds"`` or ``"both"``.

    Returns:
        The written path.

    Raises:
        ValueError: for an unknown ``x``, no rows or a row without curves.
        ImportError: without matplotlib, naming the ``plots`` extra.
    """
    axes_x = _x_axes(x)
    if not panels:
        raise ValueError("no curves to plot")
    empty = [title for title, curves in panels.items() if not curves]
    if empty:
        raise ValueError(f"no curves to plot for {empty}")
    names = _metric_names([c for curves in panels.values() for c in curves])
    fig, axes = _figure(len(panels), len(names) * len(axes_x))
    labels = dict.fromkeys(c.label for curves in panels.values() for c in curves)
    colors = {label: f"C{i}" for i, label in enumerate(labels)}
    for row, (title, curves) in zip(axes, panels.items(), strict=True):
        groups = _groups(curves)
        cells = [(metric, axis) for metric in names for axis in axes_x]
        for ax, (metric, axis) in zip(row, cells, strict=True):
            if any(metric in c.metrics for c in curves):
                _draw(ax, groups, axis, metric, title, colors)
            else:
                ax.set_axis_off()
        row[0].legend(fontsize="small", title="mean, min–max band")
    return _save(fig, out)


def plot_runs(run_dirs: Sequence[str | Path], out: str | Path, x: str = "both") -> Path:
    """:func:`read_run` on every folder, then :func:`plot_curves` (what ``torchrl-elm plot`` runs).

    Args:
        run_dirs: run folders; those with the same env and model are averaged.
        out: the PNG path.
        x: ``"frames"``, ``"seconds"`` or ``"both"``.

    Returns:
        The written path.

    Raises:
        ValueError: for no folders, or as :func:`read_run` / :func:`plot_curves`.
        FileNotFoundError: for a folder that does not exist.
    """
    if not run_dirs:
        raise ValueError("no run folders given")
    return plot_curves([read_run(d) for d in run_dirs], out, x)
