"""The benchmark table: per task and model, from ``results.json``'s data alone (re-renderable).

:func:`rows` aggregates the runs of every recipe over its seeds; :func:`speedup` is the
DQN-relative ratio; :func:`render_markdown` writes ``results.md``. Nothing here runs anything.

Examples:
    >>> speedup({"solved": 1, "solve_seconds": (2.0, 2.0, 2.0)},
    ...         {"solved": 0, "train_seconds": 30.0}, "seconds")
    {'ratio': 15.0, 'lower_bound': True}
    >>> format_speedup({'ratio': 15.0, 'lower_bound': True})
    '> 15×'
"""

from __future__ import annotations

import math
import statistics
from typing import Any, Literal

from torchrl_elm.bench.stats import mean_ci, median_iqr

BASELINE = "dqn"
"""The model every speed-up is relative to."""

Measure = Literal["seconds", "frames"]


def _mean(values: list[float]) -> float | None:
    return statistics.fmean(values) if values else None


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def rows(results: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per recipe (a task × model), in the order of ``results["recipes"]``.

    Times to threshold include the recipe's pre-training seconds; medians and IQRs are over the
    solved seeds; returns and success over the finished runs; latency and RSS from every run.
    """
    out = []
    for recipe in results["recipes"]:
        runs = [r for r in results["runs"] if r["recipe"] == recipe["name"]]
        done = [r for r in runs if r["status"] == "finished"]
        solved = [r["summary"] for r in done if r["summary"].get("solve_frames") is not None]
        pre = recipe["pretrain_seconds"]
        probes = [r["probe"] for r in done if r["probe"] and "error" not in r["probe"]]
        success = [r["summary"]["eval_success_rate"] for r in done if r["summary"].get("eval_success_rate") is not None]
        out.append({
            "task": recipe["task"], "model": recipe["model"], "recipe": recipe["name"],
            "seeds": len(runs), "failed": len(runs) - len(done), "solved": len(solved),
            "pretrain_seconds": pre,
            "solve_seconds": median_iqr([float(s["solve_seconds"]) + pre for s in solved]),
            "solve_frames": median_iqr([float(s["solve_frames"]) for s in solved]),
            "train_seconds": _median([float(r["summary"]["train_seconds"]) + pre for r in done]),
            "train_frames": _median([float(r["summary"]["frames"]) for r in done]),
            "return": mean_ci([float(r["summary"]["eval_return_mean"]) for r in done]) if done else None,
            "success": mean_ci([float(v) for v in success]) if success else None,
            "q_rmse": _mean([p["q_rmse"] for p in probes if p.get("q_rmse") is not None]),
            "optimal_action_rate": _mean([p["optimal_action_rate"] for p in probes
                                          if p.get("optimal_action_rate") is not None]),
            "latency_ms_median": _median([p["latency_ms_median"] for p in probes]),
            "latency_ms_p99": _median([p["latency_ms_p99"] for p in probes]),
            "peak_rss_mb": max((r["peak_rss_mb"] for r in runs if r.get("peak_rss_mb") is not None), default=None),
        })
    return out


def speedup(row: dict[str, Any], baseline: dict[str, Any] | None, measure: Measure) -> dict[str, Any] | None:
    """The baseline's median time (or frames) to threshold over this row's, or None.

    None when there is no baseline row or this row solved no seed. When the baseline solved no
    seed in its budget, its median training seconds (frames) stand in for its time to threshold,
    which is longer: the ratio is a lower bound (``lower_bound: True``).

    Args:
        row: a row of :func:`rows`.
        baseline: the same task's baseline row, or None.
        measure: ``"seconds"`` or ``"frames"``.
    """
    if baseline is None or not row["solved"]:
        return None
    mine = row[f"solve_{measure}"][0]
    if baseline["solved"]:
        return {"ratio": baseline[f"solve_{measure}"][0] / mine, "lower_bound": False}
    budget = baseline[f"train_{measure}"]
    return None if budget is None else {"ratio": budget / mine, "lower_bound": True}


def format_speedup(value: dict[str, Any] | None) -> str:
    """``"24×"``, ``"1.9×"``, ``"> 3.1×"`` or ``"–"``."""
    if value is None:
        return "–"
    ratio = value["ratio"]
    text = f"{ratio:.0f}×" if ratio >= 10 else f"{ratio:.2g}×"
    return f"> {text}" if value["lower_bound"] else text


def _num(value: float | None, spec: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return format(value, spec)


def _median_iqr(value: tuple[float, float, float] | None, spec: str) -> str:
    if value is None:
        return "–"
    median, q1, q3 = value
    return f"{format(median, spec)} ({format(q1, spec)}–{format(q3, spec)})"


def _ci(value: tuple[float, float] | None) -> str:
    if value is None:
        return "–"
    return f"{_num(value[0], '.2f')} ± {_num(value[1], '.2f')}"


def table_lines(results: dict[str, Any]) -> list[str]:
    """The Markdown table's lines (header, separator, one line per row)."""
    all_rows = rows(results)
    baselines = {r["task"]: r for r in all_rows if r["model"] == BASELINE}
    lines = [
        "| task | model | seeds solved | s to threshold, median (IQR) | frames to threshold, median (IQR) "
        "| final return (mean ± 95% CI) | final success (mean ± 95% CI) | speed-up vs DQN, s | speed-up vs DQN, frames "
        "| Q RMSE | optimal action | latency ms, median / p99 | peak RSS MB |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in all_rows:
        base = baselines.get(r["task"])
        failed = f" ({r['failed']} failed)" if r["failed"] else ""
        pre = f" [incl. {r['pretrain_seconds']:.1f} s pre-training]" if r["pretrain_seconds"] else ""
        latency = (f"{_num(r['latency_ms_median'], '.3f')} / {_num(r['latency_ms_p99'], '.3f')}"
                   if r["latency_ms_median"] is not None else "–")
        lines.append(
            f"| {r['task']} | {r['model']} | {r['solved']}/{r['seeds']}{failed} "
            f"| {_median_iqr(r['solve_seconds'], '.1f')}{pre} | {_median_iqr(r['solve_frames'], '.0f')} "
            f"| {_ci(r['return'])} | {_ci(r['success'])} "
            f"| {format_speedup(speedup(r, base, 'seconds'))} | {format_speedup(speedup(r, base, 'frames'))} "
            f"| {_num(r['q_rmse'], '.3f')} | {_num(r['optimal_action_rate'], '.2f')} | {latency} "
            f"| {_num(r['peak_rss_mb'], '.0f')} |"
        )
    return lines


FOOTNOTE = """\
Columns. *seeds solved*: training seeds whose periodic greedy evaluation reached the task's
threshold within the frame budget (failed = runs that crashed). *s / frames to threshold*:
training wall-clock seconds (warm-up, encoder fit and pre-training included, evaluation
excluded) and environment frames until the first evaluation at the threshold; median and
interquartile range over the solved seeds only. *final return / success*: each seed's final
greedy evaluation on held-out seeds, after training stopped; mean and 95% Student-t CI over
seeds (± – for one seed). *speed-up vs DQN*: the same task's DQN median over this row's median
(seconds, frames); "> N×" when DQN solved no seed, using DQN's median training seconds (frames)
as its time to threshold, a lower bound; "–" when this row solved no seed or there is no DQN row.
*Q RMSE*: RMSE of the learned Q(s,·) against the env oracle's exact Q*(s,·) with the run's
gamma, on fixed states (mean over seeds); *optimal action*: fraction of those states where the
greedy action is optimal; "–" where the env has no oracle. *latency*: the greedy policy's
forward on one transformed observation, batch 1, one thread (median over seeds of each run's
median and p99). *peak RSS*: the largest peak resident memory of a training process over seeds."""


def render_markdown(results: dict[str, Any]) -> str:
    """``results.md``: date, machine, command, the ``note`` if there is one, the table and the column glossary.

    Examples:
        >>> text = render_markdown({"date": "2026-12-13T12:00:00+00:00", "command": "torchrl-elm bench",
        ...     "machine": {"cpu": "x", "logical_cpus": 2, "torch": "2.13", "python": "3.11", "jobs": 2},
        ...     "recipes": [], "runs": []})
        >>> text.splitlines()[0]
        '# torchrl-elm bench'
    """
    m = results["machine"]
    load = f", load average {m['load_average']}" if m.get("load_average") else ""
    return "\n".join([
        "# torchrl-elm bench",
        "",
        f"Date: {results['date']}",
        "",
        f"Machine: {m['cpu']} ({m['logical_cpus']} logical CPUs), torch {m['torch']}, Python {m['python']}; "
        f"1 torch thread per run, {m.get('jobs', '?')} runs at a time{load}.",
        "",
        f"Command: `{results['command']}`",
        "",
        *[line for r in results.get("resumed", []) for line in (f"Resumed {r['date']}: `{r['command']}`", "")],
        *([f"Note: {results['note']}", ""] if results.get("note") else []),
        *table_lines(results),
        "",
        FOOTNOTE,
        "",
    ])
