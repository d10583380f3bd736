"""How likely a multi-seed check is to pass, read from its seeds' ``start_success.py`` reports.

Each report's ``expected_success`` (a run's greedy success over every scored start) gives that
seed's chance of passing its own final evaluation — ``eval_episodes`` fresh starts, the mean at
or above ``threshold`` (``start_success.gate_pass_probability``). The seeds are independent, so
the number of them that pass is a sum of independent Bernoulli draws (Poisson-binomial). This
prints each seed's chance, the expected number of passing seeds and P(at least k pass) for every
k: whether a cell's 4/5 (or 3/5) was its policies or the draw.

Reports written before ``start_success.py`` recorded the gate carry no ``threshold`` and
``eval_episodes``; give them with ``--threshold`` / ``--eval-episodes`` (a report that records
them must agree).

Usage::

    .venv/bin/python recipes/gate_odds.py recipes/results/defaults/slide_puzzle_depth10_chelm/start_success/s*.json \\
        --threshold 0.9 --eval-episodes 20 --out odds.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's recipes/ and torchrl_elm when run as a script

from recipes.start_success import gate_pass_probability  # noqa: E402
from torchrl_elm.atomic_files import write_text_atomic  # noqa: E402


def passing_count_distribution(probabilities: list[float]) -> list[float]:
    """P(exactly k of the independent events pass), k = 0..n, for events passing with ``probabilities``.

    Example:
        >>> [round(p, 2) for p in passing_count_distribution([0.5, 0.5])]
        [0.25, 0.5, 0.25]
    """
    for p in probabilities:
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"a pass probability must be in [0, 1], got {p}")
    exactly = [1.0]
    for p in probabilities:
        exactly = [(exactly[k] if k < len(exactly) else 0.0) * (1 - p) + (exactly[k - 1] * p if k else 0.0)
                   for k in range(len(exactly) + 1)]
    return exactly


def _gate(report: dict[str, Any], name: str, given: float | int | None, source: str) -> float | int:
    recorded = report.get(name)
    if recorded is None and given is None:
        raise ValueError(f"{source} records no {name}; give it with --{name.replace('_', '-')}")
    if recorded is not None and given is not None and recorded != given:
        raise ValueError(f"{source} records {name}={recorded}, but --{name.replace('_', '-')} {given} was given")
    return recorded if recorded is not None else given


def gate_odds(reports: list[Path], threshold: float | None = None, eval_episodes: int | None = None) -> dict[str, Any]:
    """Each seed's chance of passing its gate and the distribution of the passing count.

    Example:
        >>> gate_odds(sorted(Path("recipes/results/defaults/slide_puzzle_depth10_chelm/start_success").glob("s*.json")),
        ...           threshold=0.9, eval_episodes=20)["p_at_least"]["4"]  # doctest: +SKIP
        0.8162
    """
    if not reports:
        raise ValueError("no start_success reports given")
    seeds, chances = [], []
    for path in reports:
        report = json.loads(Path(path).read_text())
        if "expected_success" not in report:
            raise ValueError(f"{path} is not a start_success.py report (no expected_success)")
        gate_threshold = _gate(report, "threshold", threshold, str(path))
        episodes = _gate(report, "eval_episodes", eval_episodes, str(path))
        chance = gate_pass_probability(report["expected_success"], episodes, gate_threshold)
        chances.append(chance)
        seeds.append({"report": str(path), "expected_success": report["expected_success"], "threshold": gate_threshold,
                      "eval_episodes": episodes, "gate_pass_probability": round(chance, 4)})
    exactly = passing_count_distribution(chances)
    n = len(seeds)
    return {"seeds": seeds,
            "expected_passing": round(sum(k * p for k, p in enumerate(exactly)), 3),
            "p_exactly": {str(k): round(exactly[k], 4) for k in range(n + 1)},
            "p_at_least": {str(k): round(sum(exactly[k:]), 4) for k in range(n + 1)}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reports", nargs="+", type=Path, help="start_success.py JSON reports, one per seed")
    parser.add_argument("--threshold", type=float, help="the gate's threshold, for reports that lack it")
    parser.add_argument("--eval-episodes", type=int, help="the gate's episodes, for reports that lack them")
    parser.add_argument("--out", help="write the odds as JSON here")
    args = parser.parse_args()
    odds = gate_odds(args.reports, args.threshold, args.eval_episodes)
    print(json.dumps(odds, indent=2))
    if args.out:
        write_text_atomic(Path(args.out), json.dumps(odds, indent=2) + "\n")


if __name__ == "__main__":
    main()
