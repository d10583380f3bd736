"""Benchmark: LstsqHead update cost vs N and L, and the Gram accumulation's GEMM efficiency.

GEMM efficiency = achieved FLOP/s of ``LstsqHead.accumulate`` (2·N·L'² flops for ``ΦᵀΦ``, the
dominant term) / FLOP/s of ``torch.matmul`` of the same shape and dtype, measured interleaved in
the same process. Goal: ≥ 70% for L ≥ 1024.

The ``kernel`` part times a first fitted-Q solve (rows in, targets, solve) through the Gram
against the dual form that holds the rows (``LstsqHead(kernel_rows=...)``), for actions holding
fewer rows than features.

Usage:
    python recipes/bench_solver.py [--out results/bench_solver.json] [--quick] [--threads N]
        [--parts gram solve accumulate_vs_n kernel]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import torch

from torchrl_elm.machine import machine_info
from torchrl_elm.modules import LstsqHead
from torchrl_elm.solvers import solve_normal_equations


def best_of(fn, repeats: int) -> float:
    """Median wall seconds of ``fn()`` over ``repeats`` runs after one warm-up."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def gemm_rows(sizes_l, n, repeats):
    rows = []
    for width in sizes_l:
        phi = torch.randn(n, width, dtype=torch.float64)
        head = LstsqHead(in_features=width - 1, out_features=4)  # +1 bias column = width
        targets = torch.randn(n, 4, dtype=torch.float64)
        features = phi[:, :-1].contiguous()
        a, b = phi.T.contiguous(), phi
        matmul_s, accumulate_s = [], []
        for _ in range(repeats):  # interleaved A B A B
            matmul_s.append(best_of(lambda a=a, b=b: torch.matmul(a, b), 1))
            accumulate_s.append(
                best_of(lambda h=head, f=features, t=targets: h.accumulate(f, t), 1)
            )
        flops = 2.0 * n * width * width
        t_mm, t_acc = statistics.median(matmul_s), statistics.median(accumulate_s)
        rows.append(
            {
                "N": n,
                "L": width,
                "dtype": "float64",
                "matmul_seconds": t_mm,
                "accumulate_seconds": t_acc,
                "matmul_gflops": flops / t_mm / 1e9,
                "accumulate_gflops": flops / t_acc / 1e9,
                "gemm_efficiency": t_mm / t_acc,
            }
        )
        print(
            f"gram  N={n:6d} L={width:5d}  matmul {flops / t_mm / 1e9:6.1f} GFLOP/s  "
            f"accumulate {flops / t_acc / 1e9:6.1f} GFLOP/s  efficiency {t_mm / t_acc:6.1%}"
        )
    return rows


def solve_rows(sizes_l, actions, repeats):
    rows = []
    for width in sizes_l:
        head = LstsqHead(in_features=width, out_features=actions, per_output=True)
        phi = torch.randn(2 * width, width)
        head.accumulate(phi, torch.randn(2 * width), action=torch.randint(0, actions, (2 * width,)))
        # A full solve (factorisation included): the head caches its factor between solves of an
        # unchanged Gram, so time the solver on the head's statistics directly.
        n = head.total_weight
        penalty = head.ridge * torch.ones(width + 1, dtype=torch.float64)
        secs = {
            s: best_of(
                lambda h=head, s=s, n=n, p=penalty: solve_normal_equations(
                    h.gram / n, h.rhs / n, p, solver=s
                ),
                repeats,
            )
            for s in ("cholesky", "eigh")
        }
        gcv = best_of(lambda h=head: h.select_ridge_(), max(1, repeats // 2))
        rows.append(
            {
                "L": width,
                "actions": actions,
                **{f"solve_{k}_seconds": v for k, v in secs.items()},
                "gcv_select_seconds": gcv,
            }
        )
        print(
            f"solve L={width:5d} A={actions}  cholesky {secs['cholesky']:.4f} s  eigh {secs['eigh']:.4f} s  "
            f"gcv grid {gcv:.4f} s"
        )
    return rows


def accumulate_vs_n(width, sizes_n, repeats):
    rows = []
    for n in sizes_n:
        head = LstsqHead(in_features=width, out_features=4, per_output=True)
        phi, y, a = torch.randn(n, width), torch.randn(n), torch.randint(0, 4, (n,))
        secs = best_of(lambda h=head, p=phi, y=y, a=a: h.accumulate(p, y, action=a), repeats)
        rows.append({"N": n, "L": width, "actions": 4, "accumulate_seconds": secs})
        print(f"per-action accumulate N={n:6d} L={width}  {secs:.4f} s")
    return rows


def kernel_rows(width, rows_per_action, actions, repeats):
    """The first fitted-Q solve of A actions with N rows each, from the rows: through the Gram
    (its products, then its Cholesky) against the kernel form that holds the rows instead
    (``LstsqHead(kernel_rows=0)`` against the default)."""
    rows = []
    for n in rows_per_action:
        phi = torch.randn(actions * n, width)
        action = torch.arange(actions * n) % actions
        targets = torch.randn(actions * n)

        def first_solve(kernel_rows, p=phi, a=action, t=targets):
            head = LstsqHead(in_features=width, out_features=actions, per_output=True, kernel_rows=kernel_rows)
            head.add_rows_(p, a).accumulate(p, t, action=a, targets_only=True).solve_()
            return head

        if first_solve(None).stats.held_rows() is None:
            raise RuntimeError(f"{n} rows per action is over the kernel form's limit {width // 2}")
        gram_s = best_of(lambda: first_solve(0), repeats)
        kernel_s = best_of(lambda: first_solve(None), repeats)
        rows.append({"L": width, "actions": actions, "rows_per_action": n,
                     "gram_seconds": gram_s, "kernel_seconds": kernel_s})
        print(f"first solve L={width} A={actions} N={n:5d}/action  Gram {gram_s:.4f} s  "
              f"kernel form {kernel_s:.4f} s  ({gram_s / kernel_s:.1f}x)")
    return rows


PARTS = ("gram", "solve", "accumulate_vs_n", "kernel")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/bench_solver.json")
    parser.add_argument("--quick", action="store_true", help="small sizes, for a smoke run")
    parser.add_argument(
        "--threads", type=int, default=None, help="torch threads (default: torch's)"
    )
    parser.add_argument("--parts", nargs="+", choices=PARTS, default=list(PARTS), help="what to measure")
    args = parser.parse_args()
    if args.threads is not None:
        torch.set_num_threads(args.threads)
    sizes_l = [257, 513] if args.quick else [513, 1025, 2049, 4097]
    n = 2048 if args.quick else 8192
    repeats = 2 if args.quick else 5
    parts = {
        "gram": lambda: gemm_rows(sizes_l, n, repeats),
        "solve": lambda: solve_rows([128, 512] if args.quick else [256, 512, 1024, 2048], 4, repeats),
        "accumulate_vs_n": lambda: accumulate_vs_n(
            256 if args.quick else 1024,
            [1024, 4096] if args.quick else [1024, 8192, 65536],
            repeats,
        ),
        # LRF-ELM's 1,600 features (+ bias); up to the kernel form's limit of 800 rows per action.
        "kernel": lambda: kernel_rows(
            256 if args.quick else 1600, [16, 64] if args.quick else [100, 200, 400, 800], 4, repeats
        ),
    }
    result = {"machine": machine_info(), **{name: parts[name]() for name in args.parts}}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
