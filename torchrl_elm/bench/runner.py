"""Runs a benchmark: every recipe × seed as a measured child process, interleaved, resumable.

``OUT/runs/<recipe>/s<seed>/`` is each run's folder (what ``torchrl-elm train --out`` writes,
plus ``train.log``, the child's output). After every finished run ``OUT/results.json`` is
rewritten atomically, so a killed benchmark loses at most the runs in flight; ``resume=True``
then skips runs whose folder holds a finished ``summary.json`` (keeping their record), continues
a killed run's ``.s<seed>.partial`` with ``train --resume``, and starts the rest. Once every run
is done, each finished run's checkpoint is probed (:mod:`torchrl_elm.bench.probes`) with nothing
else running, so latencies are not measured under the training load; :func:`probe_missing` probes
the finished runs of a benchmark that was stopped before that.

Examples:
    >>> from torchrl_elm.bench.plan import load_recipe
    >>> spec = BenchSpec([load_recipe("cartpole_elm")], seeds=[0, 1], out=Path("results/b"))  # doctest: +SKIP
    >>> results = run_bench(spec, on_run=print)  # doctest: +SKIP
"""

from __future__ import annotations

import datetime
import json
import logging
import statistics
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from torchrl_elm.atomic_files import write_text_atomic
from torchrl_elm.bench.curves import curve_record
from torchrl_elm.bench.plan import Recipe, interleave
from torchrl_elm.bench.probes import probe_checkpoint
from torchrl_elm.bench.processes import resume_command, run_measured, train_command
from torchrl_elm.bench.trunks import ensure_trunk
from torchrl_elm.config import ConfigError, load_config
from torchrl_elm.machine import machine_info
from torchrl_elm.run_folder import SUMMARY_NAME, RunFolder

log = logging.getLogger(__name__)

RESULTS_NAME = "results.json"
SCHEMA_VERSION = 1
LOG_NAME = "train.log"


@dataclass
class BenchSpec:
    """What to run.

    Args:
        recipes: the recipes, in table order.
        seeds: training seeds, run seed-major (:func:`~torchrl_elm.bench.plan.interleave`).
        out: the benchmark folder.
        jobs: runs at a time (one core each: every run uses one torch thread).
        overrides: ``KEY=VALUE`` config overrides for every run (the common protocol).
        resume: continue the benchmark in ``out`` instead of refusing to overwrite it.
        command: the command line, recorded in ``results.json``.
        root: the runs' working directory (relative paths in the recipes resolve there).
    """

    recipes: Sequence[Recipe]
    seeds: Sequence[int]
    out: Path
    jobs: int = 2
    overrides: Sequence[str] = ()
    resume: bool = False
    command: str = ""
    root: Path = field(default_factory=Path.cwd)


def run_dir(out: Path, recipe: str, seed: int) -> Path:
    """``out/runs/<recipe>/s<seed>``."""
    return Path(out) / "runs" / recipe / f"s{seed}"


def _check(spec: BenchSpec) -> dict[str, Any] | None:
    """Validates the spec before anything runs; returns the results of the run being resumed."""
    if spec.jobs < 1:
        raise ConfigError(f"--jobs must be >= 1, got {spec.jobs}")
    if not spec.recipes or not spec.seeds:
        raise ConfigError("a benchmark needs at least one recipe and one seed")
    for recipe in spec.recipes:  # the config each run will train with, so a typo fails now
        load_config(recipe.config, [*spec.overrides, f"seed={spec.seeds[0]}"])
    path = Path(spec.out) / RESULTS_NAME
    if not path.is_file():
        return None
    if not spec.resume:
        raise ConfigError(f"{path} exists: pass --resume to continue that benchmark, or choose another --out")
    previous = json.loads(path.read_text())
    if list(previous.get("overrides", [])) != list(spec.overrides):
        raise ConfigError(f"--resume with other --set overrides ({list(spec.overrides)}) than the runs in "
                          f"{spec.out} ({previous.get('overrides')}): one protocol per benchmark")
    return previous


def _record(recipe: Recipe, seed: int, out: Path) -> dict[str, Any]:
    folder = run_dir(out, recipe.name, seed)
    return {"recipe": recipe.name, "task": recipe.task, "model": recipe.model, "seed": seed, "out": str(folder),
            "status": None, "exit_code": None, "continued": False, "reused": False, "wall_seconds": None,
            "peak_rss_mb": None, "summary": None, "curve": None, "probe": None}


def run_one(recipe: Recipe, seed: int, spec: BenchSpec) -> dict[str, Any]:
    """Trains one recipe × seed (or continues its killed run) and returns its record."""
    record = _record(recipe, seed, spec.out)
    folder = Path(record["out"])
    continued = spec.resume and RunFolder(folder).resume_dir is not None  # a killed run's staging folder
    overrides = ["threads=1", *spec.overrides]  # one core per run, whatever the recipe says
    cmd = resume_command(folder) if continued else train_command(recipe.config, seed, folder, overrides)
    measured = run_measured(cmd, cwd=spec.root, log_path=folder.parent / f"{folder.name}.{LOG_NAME}")
    record |= {"exit_code": measured.exit_code, "continued": continued, "wall_seconds": measured.wall_seconds,
               "peak_rss_mb": measured.peak_rss_mb}
    if measured.exit_code == 0 and (folder / SUMMARY_NAME).is_file():
        record |= {"status": "finished", "summary": json.loads((folder / SUMMARY_NAME).read_text()),
                   "curve": curve_record(folder)}
    else:
        record["status"] = "failed"
    return record


def _reused(recipe: Recipe, seed: int, out: Path, previous: dict[str, Any] | None) -> dict[str, Any] | None:
    """The record of an already finished run (its earlier record where there is one)."""
    folder = run_dir(out, recipe.name, seed)
    if not (folder / SUMMARY_NAME).is_file():
        return None
    summary = json.loads((folder / SUMMARY_NAME).read_text())
    for old in (previous or {}).get("runs", []):
        if old["recipe"] == recipe.name and old["seed"] == seed and old["status"] == "finished":
            return old | {"out": str(folder), "summary": summary, "reused": True,
                          "curve": old.get("curve") or curve_record(folder)}
    return _record(recipe, seed, out) | {"status": "finished", "summary": summary, "reused": True,
                                         "curve": curve_record(folder)}


def progress_line(record: dict[str, Any], done: int, total: int, eta_seconds: float | None,
                  pretrain_seconds: float = 0.0) -> str:
    """One line about a finished run, for the CLI's progress display.

    Examples:
        >>> r = {"recipe": "maze_elm", "seed": 0, "status": "finished", "wall_seconds": 9.0, "reused": False,
        ...      "summary": {"solve_frames": 5000, "solve_seconds": 4.2, "eval_return_mean": 1.0, "frames": 8000}}
        >>> progress_line(r, 1, 4, 27.0)
        'maze_elm seed 0: solved at 5000 frames / 4.2 s, final return 1.00, wall 9.0 s [1/4 done, ETA 27 s]'
        >>> progress_line(r, 4, 4, None, pretrain_seconds=6.0).split(", final")[0]
        'maze_elm seed 0: solved at 5000 frames / 4.2 s (+ 6.0 s pre-training)'
    """
    head = f"{record['recipe']} seed {record['seed']}: "
    eta = "" if eta_seconds is None else f", ETA {eta_seconds:.0f} s"
    tail = f" [{done}/{total} done{eta}]"
    if record["status"] != "finished":
        return head + f"FAILED (exit code {record['exit_code']}, see {record['out']}.{LOG_NAME})" + tail
    s = record["summary"]
    pre = f" (+ {pretrain_seconds:.1f} s pre-training)" if pretrain_seconds else ""
    solved = (f"solved at {s['solve_frames']} frames / {s['solve_seconds']:.1f} s{pre}"
              if s.get("solve_frames") is not None else f"not solved in {s['frames']} frames")
    how = "already finished" if record["reused"] else f"wall {record['wall_seconds']:.1f} s"
    return head + f"{solved}, final return {s['eval_return_mean']:.2f}, {how}" + tail


def _write(out: Path, results: dict[str, Any]) -> None:
    write_text_atomic(Path(out) / RESULTS_NAME, json.dumps(results, indent=2, default=str) + "\n")


def _order(records: dict[tuple[str, int], dict[str, Any]], plan: list[tuple[Recipe, int]]) -> list[dict[str, Any]]:
    return [records[(r.name, s)] for r, s in plan if (r.name, s) in records]


def run_bench(spec: BenchSpec, *, on_run: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Runs (or resumes) the benchmark, probes every finished run and returns ``results.json``'s data.

    Args:
        spec: what to run.
        on_run: called with :func:`progress_line` after every run (the CLI prints it).

    Raises:
        ConfigError: for a bad spec, a recipe that does not load with the overrides, or an
            existing ``results.json`` without ``resume`` — before anything runs.
    """
    previous = _check(spec)
    pretrain = {r.name: ensure_trunk(r.trunk, root=spec.root) for r in spec.recipes}
    out = Path(spec.out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    results: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "date": now if previous is None else previous["date"],
        "command": spec.command if previous is None else previous["command"],
        "resumed": [] if previous is None else [*previous.get("resumed", []), {"date": now, "command": spec.command}],
        "machine": machine_info() | {"jobs": spec.jobs},
        "seeds": list(spec.seeds),
        "overrides": list(spec.overrides),
        "recipes": [{"name": r.name, "task": r.task, "model": r.model, "config": str(r.config),
                     "trunk": r.trunk, "pretrain_seconds": pretrain[r.name]} for r in spec.recipes],
        "runs": [],
    }
    plan = interleave(spec.recipes, spec.seeds)
    records: dict[tuple[str, int], dict[str, Any]] = {}
    if spec.resume:
        for recipe, seed in plan:
            old = _reused(recipe, seed, out, previous)
            if old is not None:
                records[(recipe.name, seed)] = old
    todo = [(r, s) for r, s in plan if (r.name, s) not in records]
    walls: list[float] = []
    with ThreadPoolExecutor(max_workers=spec.jobs) as pool:
        futures = [pool.submit(run_one, r, s, spec) for r, s in todo]  # in plan order: FIFO starts interleaved
        try:
            for future in as_completed(futures):
                record = future.result()
                records[(record["recipe"], record["seed"])] = record
                results["runs"] = _order(records, plan)
                _write(out, results)
                walls.append(record["wall_seconds"])
                left = len(plan) - len(records)
                eta = statistics.fmean(walls) * -(-left // spec.jobs) if left else None
                if on_run is not None:
                    on_run(progress_line(record, len(records), len(plan), eta, pretrain[record["recipe"]]))
        except BaseException:  # Ctrl-C: start no further run (those in flight checkpoint on their SIGINT)
            for future in futures:
                future.cancel()
            raise
    results["runs"] = _order(records, plan)
    _probe_unprobed(out, results)
    _write(out, results)
    return results


def probe_missing(out: str | Path, *, on_probe: Callable[[str], None] | None = None) -> list[str]:
    """Probes the finished runs in ``out/results.json`` that have no probe yet, rewriting it after each.

    A benchmark stopped before its end (Ctrl-C, a killed job) has probed nothing: this gives its
    finished runs their Q* error, latency and memory figures, with nothing else running. Each
    probe is in ``results.json`` as soon as it is done (and ``on_probe(folder)`` is called), so
    stopping this loses none of those already made.

    Returns:
        The folders of the runs probed now (empty when every finished run had its probe).

    Example:
        >>> probe_missing("results/bench-maze")  # doctest: +SKIP
        ['results/bench-maze/runs/maze_dqn/s0']
    """
    return _probe_unprobed(Path(out), load_results(out), on_probe)


def record_missing_curves(out: str | Path) -> list[str]:
    """Reads into ``out/results.json`` the curves its finished runs' records lack, from their folders.

    A ``results.json`` written before the records kept their evaluation curve has none; where a
    run's folder is still there and still holds that run (its ``summary.json`` is the record's,
    not a later run's in the same place) its curve is read
    (:func:`~torchrl_elm.bench.curves.curve_record`) and the file rewritten once, so
    ``curves.png`` can then be drawn after the folders are gone.

    Returns:
        The folders whose curves were recorded now.

    Example:
        >>> record_missing_curves("results/bench-maze")  # doctest: +SKIP
        ['results/bench-maze/runs/maze_dqn/s0']
    """
    out = Path(out)
    results = load_results(out)
    recorded = []
    for record in results["runs"]:
        if record["status"] == "finished" and record.get("curve") is None and _holds(record):
            record["curve"] = curve_record(record["out"])
            if record["curve"] is not None:
                recorded.append(record["out"])
    if recorded:
        _write(out, results)
    return recorded


def _holds(record: dict[str, Any]) -> bool:
    """Whether the record's folder still holds its run (the same ``summary.json``)."""
    summary = Path(record["out"]) / SUMMARY_NAME
    if not summary.is_file():
        return False
    try:
        same = json.loads(summary.read_text()) == record["summary"]
    except ValueError:  # a half-written or hand-edited summary.json: not the record's run
        same = False
    if not same:
        log.warning("%s holds another run than its record's (summary.json differs): its curve is not read",
                    record["out"])
    return same


def _probe_unprobed(out: Path, results: dict[str, Any], on_probe: Callable[[str], None] | None = None) -> list[str]:
    probed = []
    for record in results["runs"]:
        if record["status"] == "finished" and record["probe"] is None:
            record["probe"] = _probe(record)
            _write(out, results)
            probed.append(record["out"])
            if on_probe is not None:
                on_probe(record["out"])
    return probed


def _probe(record: dict[str, Any]) -> dict[str, Any]:
    try:
        return probe_checkpoint(record["out"])
    except Exception as err:  # one checkpoint that cannot be probed must not lose the benchmark
        log.warning("probe of %s failed: %s", record["out"], err)
        return {"error": f"{type(err).__name__}: {err}"}


def load_results(out: str | Path) -> dict[str, Any]:
    """``out/results.json`` as written by :func:`run_bench`.

    Raises:
        FileNotFoundError: when ``out`` holds no ``results.json``.
        ValueError: when it is not JSON of this schema.
    """
    path = Path(out) / RESULTS_NAME
    if not path.is_file():
        raise FileNotFoundError(f"no {RESULTS_NAME} in {out}: run torchrl-elm bench --out {out} first")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path} is not valid JSON: {err}") from None
    if not isinstance(data, dict) or data.get("schema_version") != SCHEMA_VERSION:
        raise ValueError(f"{path} is not a torchrl-elm bench results file (schema_version {SCHEMA_VERSION})")
    return data
