"""Speed of the paper-model solver: prints figures, asserts nothing.

    python benchmarks/bench_paper.py [--n 1000000]

1. one full solve (every in-domain solution with its residual and points, scalar input)
   through the public API: median over repeated calls;
2. a vectorised solve of N beta values in one call: throughput;
3. the same equations solved by a warm-started ``scipy.optimize.root`` (hybr) from the
   previous beta's solution, which finds one solution per call: once on the paper's
   equations as written (its 4x4 matrices, ``paper.deqs``) and once on the fastest
   residual we have (the solver's own component-form forward kinematics).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
import platform
import time

import numpy as np
from scipy.optimize import root

import dws_nb
from dws_nb import _ops, paper
from dws_nb.paper.kernel import _forward

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import median_s  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1_000_000, help="beta values in the vectorised solve")
    ap.add_argument("--repeat", type=int, default=2000)
    args = ap.parse_args()
    print(f"dws_nb {dws_nb.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
          f"{platform.machine()}")

    def full_solve():
        r = dws_nb.solve_paper(beta=-0.4)
        return [(a.unknowns, a.residual, a.points) for a in r.solutions]

    t_full = median_s(full_solve, args.repeat) * 1e6
    t_core = median_s(lambda: dws_nb.solve_paper(beta=-0.4), args.repeat) * 1e6
    print(f"one full solve, all solutions + residuals + points (median of {args.repeat}): {t_full:8.1f} us")
    print(f"one solve, chosen solution only (median of {args.repeat}):                 {t_core:8.1f} us")

    beta = np.linspace(-1.2, 0.6, args.n)
    dws_nb.solve_paper(beta=beta[:1000])
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        r = dws_nb.solve_paper(beta=beta)
        best = min(best, time.perf_counter() - t0)
    ok = int(np.count_nonzero(r.ok))
    print(f"vectorised solve of {args.n} beta values: {best:.3f} s = {args.n / best:,.0f} solves/s "
          f"({ok} assemble, max residual {np.nanmax(r.residual):.1e})")

    # warm-started scipy root along a sweep of the feasible range
    sweep = np.linspace(-0.85, 0.2, 400)
    p0 = paper.resolve_params()

    def residual(x, b):
        p = dict(p0, beta=b)
        pts = _forward(_ops.SCALAR, p, dict(zip(paper.UNKNOWNS, x)))
        dU = np.subtract(pts["UprightU"], pts["UCAout"])
        dS = np.subtract(pts["UprightS"], pts["Rodout"])
        return np.concatenate([dU, dS])

    def literal(x, b):  # the paper's equations as written: its matrices, paper.deqs
        return paper.deqs(dict(p0, beta=b), dict(zip(paper.UNKNOWNS, x)))

    def warm_root(fun) -> tuple[float, float]:
        x = np.array([dws_nb.solve_paper(beta=float(sweep[0])).unknowns[n] for n in paper.UNKNOWNS])
        t0 = time.perf_counter()
        worst = 0.0
        for b in sweep:
            x = root(fun, x, args=(float(b),), method="hybr", options={"xtol": 1e-13}).x
            worst = max(worst, float(np.max(np.abs(residual(x, float(b))))))
        return (time.perf_counter() - t0) / len(sweep) * 1e6, worst

    t_literal, worst_literal = warm_root(literal)
    t_root, worst = warm_root(residual)
    t0 = time.perf_counter()
    prev = None
    for b in sweep:
        rr = dws_nb.solve_paper(beta=float(b), previous=prev)
        prev = rr.unknowns
        rr.solutions
    t_ours = (time.perf_counter() - t0) / len(sweep) * 1e6
    print(f"warm-started scipy.optimize.root (hybr) on the paper's matrix equations (paper.deqs), one solution "
          f"per call: {t_literal:8.1f} us/solve (max residual {worst_literal:.1e})")
    print(f"warm-started scipy.optimize.root (hybr) on our fastest residual (component form), one solution "
          f"per call:  {t_root:8.1f} us/solve (max residual {worst:.1e})")
    print(f"dws_nb along the same sweep, every solution, by continuity: {t_ours:8.1f} us/solve")
    print(f"speed-up over warm-started scipy root: {t_literal / t_ours:.1f}x on the paper's equations, "
          f"{t_root / t_ours:.1f}x on the fastest residual")


if __name__ == "__main__":
    main()
