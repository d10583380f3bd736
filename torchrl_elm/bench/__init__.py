"""``torchrl-elm bench``: models × seeds side by side, with a table, curves and probes.

* :mod:`~torchrl_elm.bench.plan`: recipes from names or a task × models, seeds, run order.
* :mod:`~torchrl_elm.bench.processes`: one measured training child (wall time, peak RSS).
* :mod:`~torchrl_elm.bench.trunks`: the CH-ELM pre-trained trunks, built once and timed.
* :mod:`~torchrl_elm.bench.runner`: the interleaved, resumable runs and ``results.json``.
* :mod:`~torchrl_elm.bench.probes`: decision latency, Q* RMSE and optimal-action rate.
* :mod:`~torchrl_elm.bench.stats`, :mod:`~torchrl_elm.bench.table`: ``results.md``.
* :mod:`~torchrl_elm.bench.curves`: ``curves.png``.

Examples:
    >>> from torchrl_elm.bench import render
    >>> render("results/bench-maze")  # doctest: +SKIP
    (PosixPath('results/bench-maze/results.md'), PosixPath('results/bench-maze/curves.png'))
"""

from __future__ import annotations

from pathlib import Path

from torchrl_elm.atomic_files import write_text_atomic
from torchrl_elm.bench.curves import write_curves
from torchrl_elm.bench.runner import BenchSpec, load_results, run_bench
from torchrl_elm.bench.table import render_markdown

__all__ = ["BenchSpec", "load_results", "render", "run_bench"]


def render(out: str | Path) -> tuple[Path, Path | None]:
    """(Re)writes ``out/results.md`` and ``out/curves.png`` from ``out/results.json``.

    Returns:
        The two paths (the PNG's None when no run logged evaluations).

    Raises:
        FileNotFoundError, ValueError: as :func:`~torchrl_elm.bench.runner.load_results`.
    """
    results = load_results(out)
    md = write_text_atomic(Path(out) / "results.md", render_markdown(results))
    return md, write_curves(results, Path(out) / "curves.png")
