"""``results.md`` and ``curves.png`` from ``results.json`` alone (``torchrl-elm bench --render``).

Examples:
    >>> render("results/bench-maze")  # doctest: +SKIP
    (PosixPath('results/bench-maze/results.md'), PosixPath('results/bench-maze/curves.png'))
"""

from __future__ import annotations

import logging
from pathlib import Path

from torchrl_elm.atomic_files import write_text_atomic
from torchrl_elm.bench.curves import write_curves
from torchrl_elm.bench.runner import load_results
from torchrl_elm.bench.table import render_markdown

log = logging.getLogger(__name__)

MARKDOWN_NAME = "results.md"
CURVES_NAME = "curves.png"


def render(out: str | Path) -> tuple[Path, Path | None]:
    """(Re)writes ``out/results.md`` and ``out/curves.png`` from ``out/results.json``.

    Where no run has a curve (none logged evaluations, or records from before curves were kept
    whose folders are gone) an older ``curves.png`` is left as it is (logged): it may be the only
    figure of those runs.

    Returns:
        The two paths (the PNG's None when no run has a curve).

    Raises:
        FileNotFoundError, ValueError: as :func:`~torchrl_elm.bench.runner.load_results`.
    """
    results = load_results(out)
    md = write_text_atomic(Path(out) / MARKDOWN_NAME, render_markdown(results))
    png = write_curves(results, Path(out) / CURVES_NAME)
    if png is None and (Path(out) / CURVES_NAME).is_file():
        log.warning("%s left as it was: no run's record has a curve to draw", Path(out) / CURVES_NAME)
    return md, png
