"""Benchmark: ELM feature extractors vs a small Adam-trained CNN on sklearn's 8x8 digits.

Split: ``train_test_split(test_size=0.3, random_state=0)`` of ``load_digits`` (1257 train /
540 test), pixels scaled to ``[0, 1]`` (``/16``). For every seed the three ELMs
(:class:`RandomFeatures` on the 64-vector, :class:`HELMEncoder` and :class:`LRFEncoder` on the
``(1, 8, 8)`` image), each through :class:`ELMClassifier`, and the CNN are run interleaved
(ELMs then CNN on even seeds, CNN then ELMs on odd seeds), so that load on the shared machine
hits both sides alike. One untimed warm-up pass of every model runs first.

Threads: both sides run with ``torch.set_num_threads(1)`` by default (``--threads``). On the
shared 2-core machine, 2 intra-op threads made the CNN's epochs and the H-ELM fit 20-50x slower
whenever another process held a core (OpenMP threads waiting at barriers for a descheduled
peer), so 2-thread timings measured the neighbours, not the models.

Metric glossary:
    test acc: accuracy on the 540 test images (ELM: after the single fit; CNN: the best over
        all epochs, i.e. selected on the test set, which flatters the CNN).
    fit s: ELM wall seconds of ``ELMClassifier.fit`` (encoder ``fit_`` + Gram accumulation +
        head solve), fixed ridge.
    s to best: CNN wall seconds of training (test evaluations excluded) up to the end of the
        epoch that first reached its best test accuracy.
    ratio: per seed, CNN s to best / ELM fit s of that seed (paired, same run); the median
        over seeds is reported.
    GCV ridge: the ridge ``ridge="gcv"`` picks from the training data alone (a separate fit).

Usage:
    python recipes/bench_digits.py [--seeds 0 1 2 3 4] [--out results/bench_digits.json] [--quick]
"""

from __future__ import annotations

import argparse
import datetime
import json
import shlex
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import torch
from torch import Tensor, nn

from torchrl_elm.machine import load_average, machine_info
from torchrl_elm.modules import HELMEncoder, LRFEncoder, RandomFeatures
from torchrl_elm.modules.base import FeatureModule
from torchrl_elm.supervised import ELMClassifier

Split = tuple[Tensor, Tensor, Tensor, Tensor]


@dataclass(frozen=True)
class ELMConfig:
    """One ELM of the benchmark: an encoder factory and the fixed ridge of its head."""

    name: str
    """Row label."""
    make: Callable[[int], FeatureModule]
    """``make(seed)`` builds the (unfitted) encoder."""
    ridge: float
    """λ on the normalised Gram ``G/n`` (bias column included)."""
    flat: bool
    """Feed the flattened 64-vector instead of the ``(1, 8, 8)`` image."""
    description: str
    """Hyperparameters, for the table."""


def elm_configs(quick: bool = False) -> list[ELMConfig]:
    """The three ELMs; ``quick`` shrinks them for the smoke test (accuracy not meaningful)."""
    rf_l = 200 if quick else 2000
    helm_h, helm_l = ((50, 50), 200) if quick else ((700, 700), 2000)
    lrf_k = 8 if quick else 64
    return [
        ELMConfig(
            name="RandomFeatures",
            make=lambda seed: RandomFeatures(
                in_shape=64, num_features=rf_l, activation="tanh", seed=seed
            ),
            ridge=1e-4,
            flat=True,
            description=f"{rf_l} tanh units, W~N(0,1/64), b~N(0,1)",
        ),
        ELMConfig(
            name="HELMEncoder",
            make=lambda seed: HELMEncoder(
                in_shape=(1, 8, 8), hidden_sizes=helm_h, num_features=helm_l, seed=seed
            ),
            ridge=1e-8,
            flat=False,
            description=(
                f"{'-'.join(map(str, (*helm_h, helm_l)))}, textbook FISTA x50, l1 1e-3, s=0.8, "
                "z-scored input"
            ),
        ),
        ELMConfig(
            name="LRFEncoder",
            make=lambda seed: LRFEncoder(
                in_shape=(1, 8, 8),
                num_maps=lrf_k,
                filter_size=3,
                pool_size=3,
                pool_stride=2,
                seed=seed,
            ),
            ridge=1e-4,
            flat=False,
            description=f"K={lrf_k} orthogonal 3x3 filters, sqrt pool 3 stride 2, z-scored input",
        ),
    ]


@dataclass(frozen=True)
class CNNConfig:
    """The gradient-trained baseline: 2 conv layers + linear, Adam, CPU."""

    channels: tuple[int, int] = (32, 64)
    """Output channels of the two 3x3 (padding 1) ReLU conv layers; a 2x2 max-pool follows."""
    dropout: float = 0.25
    """Dropout before the linear layer."""
    lr: float = 1e-3
    """Adam learning rate."""
    batch_size: int = 32
    """Minibatch size (reshuffled every epoch)."""
    epochs: int = 50
    """Epochs; the test accuracy is evaluated after each."""


def load_split() -> Split:
    """sklearn's 8x8 digits as ``(N, 1, 8, 8)`` floats in ``[0, 1]``, split 70/30, random_state=0."""
    from sklearn.datasets import load_digits
    from sklearn.model_selection import train_test_split

    x, y = load_digits(return_X_y=True)
    x = torch.tensor(x / 16.0, dtype=torch.float32).reshape(-1, 1, 8, 8)
    x_tr, x_te, y_tr, y_te = train_test_split(x, torch.tensor(y), test_size=0.3, random_state=0)
    return x_tr, x_te, y_tr, y_te


def fit_elm(cfg: ELMConfig, seed: int, split: Split, ridge: float | str | None = None):
    """Fits ``cfg`` with ``seed``; returns ``(model, test accuracy, fit seconds)``."""
    x_tr, x_te, y_tr, y_te = split
    if cfg.flat:
        x_tr, x_te = x_tr.reshape(len(x_tr), -1), x_te.reshape(len(x_te), -1)
    model = ELMClassifier(cfg.make(seed), ridge=cfg.ridge if ridge is None else ridge)
    start = time.perf_counter()
    model.fit(x_tr, y_tr)
    seconds = time.perf_counter() - start
    return model, model.score(x_te, y_te), seconds


def make_cnn(cfg: CNNConfig) -> nn.Sequential:
    """``conv3x3-ReLU-conv3x3-ReLU-maxpool2-dropout-linear`` on ``(N, 1, 8, 8)``."""
    c1, c2 = cfg.channels
    return nn.Sequential(
        nn.Conv2d(1, c1, 3, padding=1),
        nn.ReLU(),
        nn.Conv2d(c1, c2, 3, padding=1),
        nn.ReLU(),
        nn.MaxPool2d(2),
        nn.Flatten(),
        nn.Dropout(cfg.dropout),
        nn.Linear(c2 * 4 * 4, 10),
    )


def train_cnn(cfg: CNNConfig, seed: int, split: Split) -> dict:
    """Trains the CNN for ``cfg.epochs``; returns the best test accuracy, its epoch and timings."""
    x_tr, x_te, y_tr, y_te = split
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    net = make_cnn(cfg)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    best_acc, best_epoch, to_best, train_s = -1.0, 0, 0.0, 0.0
    wall_start = time.perf_counter()
    for epoch in range(1, cfg.epochs + 1):
        start = time.perf_counter()
        net.train()
        perm = torch.randperm(len(x_tr), generator=gen)
        for i in range(0, len(perm), cfg.batch_size):
            idx = perm[i : i + cfg.batch_size]
            opt.zero_grad(set_to_none=True)
            nn.functional.cross_entropy(net(x_tr[idx]), y_tr[idx]).backward()
            opt.step()
        train_s += time.perf_counter() - start
        net.eval()
        with torch.no_grad():
            acc = float((net(x_te).argmax(1) == y_te).double().mean())
        if acc > best_acc:
            best_acc, best_epoch, to_best = acc, epoch, train_s
    return {
        "seed": seed,
        "best_test_acc": best_acc,
        "best_epoch": best_epoch,
        "seconds_to_best": to_best,
        "train_seconds": train_s,
        "wall_seconds": time.perf_counter() - wall_start,
        "num_parameters": sum(p.numel() for p in net.parameters()),
    }


def mean_std(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for a single value)."""
    values = list(values)
    return statistics.fmean(values), statistics.stdev(values) if len(values) > 1 else 0.0


@dataclass
class Results:
    """Everything one run records (saved as JSON)."""

    machine: dict
    date: str
    command: str
    config: dict
    elm: dict[str, list[dict]] = field(default_factory=dict)
    cnn: list[dict] = field(default_factory=list)
    summary: dict = field(default_factory=dict)


def run_elm_seed(cfg: ELMConfig, seed: int, split: Split, gcv: bool) -> dict:
    """One seed of one ELM: fixed-ridge fit (timed), and optionally a GCV fit."""
    model, acc, seconds = fit_elm(cfg, seed, split)
    record = {
        "seed": seed,
        "test_acc": acc,
        "fit_seconds": seconds,
        "ridge": cfg.ridge,
        "num_features": model.encoder_.out_features,
    }
    if gcv:
        gmodel, gacc, gseconds = fit_elm(cfg, seed, split, ridge="gcv")
        record.update(
            gcv_ridge=float(gmodel.head_.selected_ridge), gcv_test_acc=gacc, gcv_fit_seconds=gseconds
        )
    return record


def summarise(res: Results, cnn_mean_to_best: float) -> None:
    """Fills ``res.summary`` with mean ± std per model and the paired time ratios."""
    cnn_by_seed = {r["seed"]: r for r in res.cnn}
    for name, records in res.elm.items():
        acc = mean_std([r["test_acc"] for r in records])
        fit = mean_std([r["fit_seconds"] for r in records])
        ratios = [cnn_by_seed[r["seed"]]["seconds_to_best"] / r["fit_seconds"] for r in records]
        entry = {
            "test_acc_mean": acc[0],
            "test_acc_std": acc[1],
            "fit_seconds_mean": fit[0],
            "fit_seconds_std": fit[1],
            "ridge": records[0]["ridge"],
            "num_features": records[0]["num_features"],
            "cnn_to_best_over_fit_median": statistics.median(ratios),
            "cnn_to_best_over_fit_per_seed": ratios,
            "cnn_to_best_mean_over_fit_mean": cnn_mean_to_best / fit[0],
        }
        if "gcv_ridge" in records[0]:
            entry["gcv_ridges"] = [r["gcv_ridge"] for r in records]
            entry["gcv_test_acc_mean"], entry["gcv_test_acc_std"] = mean_std(
                [r["gcv_test_acc"] for r in records]
            )
        res.summary[name] = entry
    cnn = {}
    for key in ("best_test_acc", "best_epoch", "seconds_to_best", "train_seconds"):
        cnn[f"{key}_mean"], cnn[f"{key}_std"] = mean_std([r[key] for r in res.cnn])
    cnn["num_parameters"] = res.cnn[0]["num_parameters"]
    res.summary["CNN"] = cnn


def markdown(res: Results) -> str:
    """The run as Markdown: header (date, machine, command) and two tables."""
    m = res.machine
    seeds = res.config["seeds"]
    lines = [
        f"Digits benchmark, {res.date}; {m['cpu']}, {m['logical_cpus']} logical CPUs, "
        f"torch {m['torch']} with {m['torch_threads']} threads; load average "
        f"{m['load_average']} at start, {m['load_average_end']} at end.",
        "",
        f"Command: `{res.command}`; seeds {seeds}; mean ± sample std over seeds.",
        "",
        "| model | features | ridge | test acc (%) | fit s | CNN s to best / ELM fit s "
        "(median of paired seeds) | GCV ridges | test acc at GCV ridge (%) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | --- | ---: |",
    ]
    for name, s in res.summary.items():
        if name == "CNN":
            continue
        gcv = ", ".join(f"{r:.0e}" for r in s.get("gcv_ridges", [])) or "—"
        gcv_acc = (
            f"{100 * s['gcv_test_acc_mean']:.2f} ± {100 * s['gcv_test_acc_std']:.2f}"
            if "gcv_test_acc_mean" in s
            else "—"
        )
        lines.append(
            f"| {name} | {s['num_features']} | {s['ridge']:.0e} | "
            f"{100 * s['test_acc_mean']:.2f} ± {100 * s['test_acc_std']:.2f} | "
            f"{s['fit_seconds_mean']:.3f} ± {s['fit_seconds_std']:.3f} | "
            f"{s['cnn_to_best_over_fit_median']:.1f}× | {gcv} | {gcv_acc} |"
        )
    c = res.summary["CNN"]
    lines += [
        "",
        "| baseline | parameters | best test acc (%) | best epoch | s to best | total train s |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
        f"| CNN (Adam) | {c['num_parameters']} | "
        f"{100 * c['best_test_acc_mean']:.2f} ± {100 * c['best_test_acc_std']:.2f} | "
        f"{c['best_epoch_mean']:.1f} ± {c['best_epoch_std']:.1f} | "
        f"{c['seconds_to_best_mean']:.2f} ± {c['seconds_to_best_std']:.2f} | "
        f"{c['train_seconds_mean']:.2f} ± {c['train_seconds_std']:.2f} |",
        "",
        "ELM configurations:",
    ]
    lines += [f"* {e['name']}: {e['description']}" for e in res.config["elm"]]
    cnn_cfg = res.config["cnn"]
    lines.append(
        f"* CNN: conv3x3({cnn_cfg['channels'][0]})-ReLU-conv3x3({cnn_cfg['channels'][1]})-ReLU-"
        f"maxpool2-dropout({cnn_cfg['dropout']})-linear(10), Adam lr {cnn_cfg['lr']}, batch "
        f"{cnn_cfg['batch_size']}, {cnn_cfg['epochs']} epochs, best test accuracy over epochs."
    )
    return "\n".join(lines) + "\n"


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """The command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=None,
        help="feature / init seeds (default 0 1 2 3 4; --quick: 0)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("results/bench_digits.json"),
        help="JSON path; the Markdown table goes next to it with suffix .md",
    )
    parser.add_argument(
        "--quick", action="store_true", help="smoke mode: seed 0, tiny models, 3 CNN epochs"
    )
    parser.add_argument("--epochs", type=int, default=None, help="CNN epochs (default 50)")
    parser.add_argument(
        "--no-gcv",
        dest="gcv",
        action="store_false",
        help="skip the extra ridge='gcv' fit per ELM and seed",
    )
    parser.add_argument(
        "--threads",
        type=int,
        default=1,
        help="torch.set_num_threads for both sides (default 1, see the docstring)",
    )
    args = parser.parse_args(argv)
    if args.epochs is not None and args.epochs < 1:
        parser.error(f"--epochs must be >= 1, got {args.epochs}")
    if args.threads < 1:
        parser.error(f"--threads must be >= 1, got {args.threads}")
    return args


def main(argv: Sequence[str] | None = None) -> dict:
    """Runs the benchmark; prints and saves the tables; returns the results as a dict."""
    args = parse_args(argv)
    torch.set_num_threads(args.threads)
    seeds = args.seeds if args.seeds is not None else ([0] if args.quick else [0, 1, 2, 3, 4])
    elms = elm_configs(args.quick)
    cnn_cfg = CNNConfig(epochs=args.epochs or (3 if args.quick else CNNConfig.epochs))
    command = shlex.join(
        ["python", "recipes/bench_digits.py", *(sys.argv[1:] if argv is None else argv)]
    )
    res = Results(
        machine=machine_info(),
        date=datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        command=command,
        config={
            "seeds": seeds,
            "quick": args.quick,
            "gcv": args.gcv,
            "split": "load_digits()/16, train_test_split(test_size=0.3, random_state=0)",
            "elm": [{"name": e.name, "ridge": e.ridge, "description": e.description} for e in elms],
            "cnn": asdict(cnn_cfg),
        },
    )
    split = load_split()

    # untimed warm-up of every code path (allocator, oneDNN/BLAS initialisation)
    for cfg in elms:
        fit_elm(cfg, 0, split)
    train_cnn(CNNConfig(**{**asdict(cnn_cfg), "epochs": 1}), 0, split)

    for k, seed in enumerate(seeds):

        def elm_side(seed=seed):
            for cfg in elms:
                rec = run_elm_seed(cfg, seed, split, args.gcv)
                res.elm.setdefault(cfg.name, []).append(rec)
                print(
                    f"seed {seed} {cfg.name:15s} acc {rec['test_acc']:.4f}  fit {rec['fit_seconds']:.3f} s",
                    flush=True,
                )

        def cnn_side(seed=seed):
            rec = train_cnn(cnn_cfg, seed, split)
            res.cnn.append(rec)
            print(
                f"seed {seed} {'CNN':15s} best {rec['best_test_acc']:.4f} at epoch "
                f"{rec['best_epoch']} ({rec['seconds_to_best']:.2f} s; {rec['train_seconds']:.2f} s "
                "total)",
                flush=True,
            )

        for side in (elm_side, cnn_side) if k % 2 == 0 else (cnn_side, elm_side):
            side()

    res.machine["load_average_end"] = load_average()
    summarise(res, statistics.fmean(r["seconds_to_best"] for r in res.cnn))
    table = markdown(res)
    print()
    print(table)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    out = asdict(res)
    args.out.write_text(json.dumps(out, indent=2) + "\n")
    args.out.with_suffix(".md").write_text(table)
    print(f"wrote {args.out} and {args.out.with_suffix('.md')}")
    return out


if __name__ == "__main__":
    main()
