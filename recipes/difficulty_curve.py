"""How do recipes fare as one difficulty knob rises? Held-out success vs the knob's value.

    python recipes/difficulty_curve.py --recipes slide_puzzle_helm --knob env_kwargs.scramble_depth \\
        --values 2,4,6,8,10,20 --seeds 0-2 --out results/puzzle_depth
    python recipes/difficulty_curve.py ... --resume      # finished runs are kept, killed ones continued
    python recipes/difficulty_curve.py ... --set frames=40000   # every run with a larger budget

Each value is one ``torchrl-elm bench`` of the recipes with ``--set KNOB=VALUE`` (the same measured
child processes, probes, resume, ``results.md`` and ``curves.png``), in ``OUT/<value>/``; everything else is the recipe's own
(budget, evaluation, stop rule). Writes ``OUT/curve.json`` (every value's table rows),
``OUT/curve.md`` (seeds solved, held-out success and return per recipe × value) and
``OUT/curve.png`` (held-out success vs the value, one line per recipe, a band of the 95% CI).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's torchrl_elm when run as a script

from torchrl_elm.bench.plan import load_recipe, parse_list, parse_seeds  # noqa: E402
from torchrl_elm.bench.report import render  # noqa: E402
from torchrl_elm.bench.runner import BenchSpec, run_bench  # noqa: E402
from torchrl_elm.bench.table import rows  # noqa: E402
from torchrl_elm.machine import machine_info  # noqa: E402


def curve(recipes: list[str], knob: str, values: list[str], seeds: list[int], out: Path, *, jobs: int = 2,
          overrides: Sequence[str] = (), resume: bool = False) -> dict[str, Any]:
    """Benches ``recipes`` at every value of ``knob`` (after ``overrides``); the table rows of each value."""
    plan = [load_recipe(name) for name in recipes]
    points = []
    for value in values:
        spec = BenchSpec(plan, seeds, out / value, jobs=jobs, overrides=[*overrides, f"{knob}={value}"],
                         resume=resume, command=" ".join(sys.argv))
        results = run_bench(spec, on_run=lambda line, v=value: print(f"{knob}={v}: {line}", flush=True))
        render(out / value)  # its results.md and curves.png, as torchrl-elm bench writes them
        points.append({"value": value, "rows": rows(results)})
    return {"knob": knob, "values": values, "recipes": recipes, "seeds": seeds, "overrides": list(overrides),
            "machine": machine_info(),
            "command": " ".join(sys.argv), "points": points}


def markdown(result: dict[str, Any]) -> str:
    """The curve as a table: one line per recipe × value."""
    lines = [f"Held-out final evaluation vs `{result['knob']}` (seeds {result['seeds']}; "
             f"{result['machine']['cpu']}, {result['machine']['date']}).", "",
             f"| recipe | {result['knob']} | seeds solved | held-out success (mean ± 95% CI) | held-out return |",
             "|---|---:|---:|---:|---:|"]
    for point in result["points"]:
        for row in point["rows"]:
            success = "–" if row["success"] is None else f"{row['success'][0]:.2f} ± {row['success'][1]:.2f}"
            ret = "–" if row["return"] is None else f"{row['return'][0]:.2f} ± {row['return'][1]:.2f}"
            lines.append(f"| {row['recipe']} | {point['value']} | {row['solved']}/{row['seeds']} | {success} | {ret} |")
    return "\n".join(lines) + "\n"


def plot(result: dict[str, Any], path: Path) -> None:
    """Held-out success vs the knob's value, one line per recipe with its 95% CI band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    x = [float(p["value"]) for p in result["points"]]
    for i, recipe in enumerate(result["recipes"]):
        stats = [next(r["success"] for r in p["rows"] if r["recipe"] == recipe) or (float("nan"), 0.0)
                 for p in result["points"]]
        mean = [s[0] for s in stats]
        ax.plot(x, mean, marker="o", label=recipe)
        ax.fill_between(x, [m - s[1] for m, s in zip(mean, stats, strict=True)], [m + s[1] for m, s in zip(mean, stats, strict=True)],
                        alpha=0.2, color=f"C{i}")
    ax.set(xlabel=result["knob"], ylabel="held-out success", ylim=(-0.05, 1.05))
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recipes", required=True, help="comma-separated recipe names (torchrl-elm recipes)")
    parser.add_argument("--knob", required=True, help="the config key to vary, e.g. env_kwargs.scramble_depth")
    parser.add_argument("--values", required=True, help="comma-separated values of the knob, e.g. 2,4,6")
    parser.add_argument("--seeds", default="0-2", help="training seeds (default: %(default)s)")
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time (default: %(default)s)")
    parser.add_argument("--out", required=True, help="folder of the benches and the curve")
    parser.add_argument("--resume", action="store_true", help="keep the finished runs in --out")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="a config override for every run (the common protocol)")
    args = parser.parse_args()
    out = Path(args.out)
    result = curve(parse_list(args.recipes, "--recipes"), args.knob, parse_list(args.values, "--values"),
                   parse_seeds(args.seeds), out, jobs=args.jobs, overrides=args.overrides, resume=args.resume)
    (out / "curve.json").write_text(json.dumps(result, indent=2))
    (out / "curve.md").write_text(markdown(result))
    plot(result, out / "curve.png")
    print(markdown(result))
    print(f"results: {out / 'curve.json'}, {out / 'curve.md'}, {out / 'curve.png'}")


if __name__ == "__main__":
    main()
