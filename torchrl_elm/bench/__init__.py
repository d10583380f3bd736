"""``torchrl-elm bench``: models × seeds side by side, with a table, curves and probes.

* :mod:`~torchrl_elm.bench.plan`: recipes from names or a task × models, seeds, run order.
* :mod:`~torchrl_elm.bench.processes`: one measured training child (wall time, peak RSS).
* :mod:`~torchrl_elm.bench.trunks`: the CH-ELM pre-trained trunks, built once and timed.
* :mod:`~torchrl_elm.bench.runner`: the interleaved, resumable runs and ``results.json``.
* :mod:`~torchrl_elm.bench.probes`: decision latency, Q* RMSE and optimal-action rate.
* :mod:`~torchrl_elm.bench.stats`, :mod:`~torchrl_elm.bench.table`: ``results.md``'s numbers.
* :mod:`~torchrl_elm.bench.curves`: ``curves.png``.
* :mod:`~torchrl_elm.bench.report`: both files, re-rendered from ``results.json``.

The package imports nothing itself, so the CLI can read :mod:`~torchrl_elm.bench.plan` without
loading TorchRL.

Examples:
    >>> from torchrl_elm.bench.runner import BenchSpec, run_bench  # doctest: +SKIP
    >>> from torchrl_elm.bench.plan import task_recipes  # doctest: +SKIP
    >>> run_bench(BenchSpec(task_recipes("maze", ["elm", "helm"]), seeds=[0, 1], out=Path("results/b")))  # doctest: +SKIP
"""
