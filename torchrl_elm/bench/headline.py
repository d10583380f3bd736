"""The README's headline: per task, the best ELM model against DQN, from one or more ``results.json``.

The best ELM model of a task is its fastest (median seconds to threshold) among the non-DQN
rows that solved at least half their seeds and whose held-out final return — the measure the
threshold is on; the success rate where the reward is 1 on success — is not more than 2% of the
threshold below DQN's — the fastest of those rows regardless of quality when none is that good. The claim is met on a task
when that model reaches the threshold ≥ 10× faster than DQN in wall-clock seconds at that quality.

Examples:
    >>> row = {"task": "maze", "model": "helm", "solved": 5, "seeds": 5, "solve_seconds": (10.0, 9.0, 11.0),
    ...        "solve_frames": (5000.0, 5000.0, 5000.0), "success": (1.0, 0.0), "return": (1.0, 0.0),
    ...        "train_seconds": 20.0, "train_frames": 6000.0}
    >>> dqn = {**row, "model": "dqn", "solve_seconds": (300.0, 250.0, 350.0), "solve_frames": (4e4, 3e4, 5e4)}
    >>> best_elm([row, dqn], threshold=0.9)["model"]
    'helm'
    >>> verdict(row, dqn, threshold=0.9)
    'yes (30×)'
"""

from __future__ import annotations

from typing import Any

from torchrl_elm.bench.table import BASELINE, format_speedup, rows, speedup

CLAIM = 10.0
"""The wall-clock speed-up the project is built for (the thesis's order of magnitude)."""
START, END = "<!-- bench-headline:start -->", "<!-- bench-headline:end -->"
"""The markers of the generated block in the README."""


def best_elm(task_rows: list[dict[str, Any]], *, threshold: float | None) -> dict[str, Any] | None:
    """The fastest non-DQN row that solved at least half its seeds at DQN's quality (or at any), or None."""
    candidates = [r for r in task_rows if r["model"] != BASELINE and r["seeds"] and 2 * r["solved"] >= r["seeds"]]
    dqn = next((r for r in task_rows if r["model"] == BASELINE), None)
    good = [r for r in candidates if _quality_gap(r, dqn, threshold) is None]
    return min(good or candidates, key=lambda r: r["solve_seconds"][0], default=None)


def _quality_gap(row: dict[str, Any], dqn: dict[str, Any] | None, threshold: float | None) -> str | None:
    """Why ``row``'s held-out final return is more than 2% of the threshold below DQN's, or None."""
    mine, theirs = _final(row), _final(dqn) if dqn else None
    if mine is None or theirs is None:
        return None
    tolerance = 0.02 * abs(threshold or 1.0)
    return f"final return {mine:.2f} vs DQN's {theirs:.2f}" if mine < theirs - tolerance else None


def _final(row: dict[str, Any]) -> float | None:
    """The held-out final return, what the threshold judges (sorting's and rock-paper-scissors'
    success is every object sorted, every round won: stricter than the return they are solved on)."""
    return row["return"][0] if row.get("return") is not None else None


def verdict(elm: dict[str, Any] | None, dqn: dict[str, Any] | None, *, threshold: float | None) -> str:
    """``"yes (N×)"`` or ``"no: <why>"`` for the ≥ 10× claim on one task."""
    if elm is None:
        return "no: no ELM model solved half its seeds"
    if dqn is None:
        return "– (no DQN row)"
    ratio = speedup(elm, dqn, "seconds")
    if ratio is None:
        return "– (DQN has no budget figures)"
    gap = _quality_gap(elm, dqn, threshold)
    if gap is not None:
        return f"no: {gap}"
    if ratio["ratio"] >= CLAIM:
        return f"yes ({format_speedup(ratio)})"
    return f"no: {format_speedup(ratio)}"


def headline_lines(results: list[dict[str, Any]]) -> list[str]:
    """The headline table of every task in ``results`` (one or more loaded ``results.json``)."""
    lines = ["| task | best ELM model | seeds solved | s to threshold | frames | DQN seeds solved | DQN s to threshold "
             "| DQN frames | speed-up, s / frames | final (ELM / DQN) | ≥ 10× at equal quality |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for result in results:
        all_rows = rows(result)
        thresholds = {run["task"]: run["summary"].get("threshold") for run in result["runs"] if run.get("summary")}
        for task in dict.fromkeys(r["task"] for r in all_rows):
            task_rows = [r for r in all_rows if r["task"] == task]
            elm = best_elm(task_rows, threshold=thresholds.get(task))
            dqn = next((r for r in task_rows if r["model"] == BASELINE), None)
            lines.append(_line(task, elm, dqn, thresholds.get(task)))
    return lines


def _line(task: str, elm: dict[str, Any] | None, dqn: dict[str, Any] | None, threshold: float | None) -> str:
    def solved(r):
        return f"{r['solved']}/{r['seeds']}" if r else "–"

    def median(r, key, spec):
        return format(r[key][0], spec) if r and r.get(key) else ("never" if r else "–")

    speed = "–"
    if elm is not None and dqn is not None:
        speed = f"{format_speedup(speedup(elm, dqn, 'seconds'))} / {format_speedup(speedup(elm, dqn, 'frames'))}"
    finals = [_final(r) if r else None for r in (elm, dqn)]
    final = " / ".join("–" if f is None else f"{f:.2f}" for f in finals)
    return (f"| {task} | {elm['model'] if elm else '–'} | {solved(elm)} | {median(elm, 'solve_seconds', '.1f')} "
            f"| {median(elm, 'solve_frames', '.0f')} | {solved(dqn)} | {median(dqn, 'solve_seconds', '.1f')} "
            f"| {median(dqn, 'solve_frames', '.0f')} | {speed} | {final} | {verdict(elm, dqn, threshold=threshold)} |")


def replace_block(text: str, block: str) -> str:
    """``text`` with the part between :data:`START` and :data:`END` replaced by ``block``.

    Raises:
        ValueError: when the markers are missing or out of order.
    """
    start, end = text.find(START), text.find(END)
    if start < 0 or end < start:
        raise ValueError(f"the README has no {START} … {END} block to replace")
    return text[: start + len(START)] + "\n" + block.rstrip("\n") + "\n" + text[end:]
