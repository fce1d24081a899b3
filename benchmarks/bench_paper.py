"""Speed of the paper-model solver: prints each figure next to its target, asserts nothing.

    python benchmarks/bench_paper.py [--n 1000000] [--repeat 3000] [--workers 2,1] [--times 5]

1. one solve through the public API, scalar input (status, chosen unknowns, points,
   residual), and the same with every in-domain solution's unknowns, residual and
   points read: median over repeated calls;
2. the same six equations solved by a warm-started ``scipy.optimize.root`` (hybr) from
   the previous beta's solution along a sweep, which finds one solution per call, on the
   component-form residual (the solver's own forward kinematics; and, for reference, on
   the paper's 4x4 matrix equations ``paper.deqs``), against ``solve_paper`` along the
   same sweep by continuity (full result), timed in the same run;
3. a vectorised solve of N beta values in one call (a sweep: the other parameters
   fixed) on each worker count of ``--workers`` (``dws_nb.paper.solve.WORKERS``: forked
   worker processes, see ``dws_nb._parallel``), against issue 12's targets (its own
   figure, 0.9-1.1e6/s, was this sweep), and of N parameter sets with all 22 parameters
   random (a Monte-Carlo tolerance study: a stress case, printed beside the sweep's target
   without a verdict), best of ``--times`` calls; the CPU time counts the workers' too, and
   for several workers the rate it allows on idle cores (N x workers / CPU time) is
   printed beside the measured one;
4. the largest residual of the literal equations over the vectorised solves.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import root

import dws_nb
from dws_nb import _ops, _parallel, paper
from dws_nb.paper import solve as paper_solve
from dws_nb.paper.kernel import _forward

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import median_s  # noqa: E402

TARGET_SCALAR_US = 30.0
TARGET_VS_ROOT = 10.0
TARGET_PER_S_ALL_CORES = 3e6
TARGET_PER_S_ONE_CORE = 1.5e6
TARGET_RESIDUAL = 1e-10


def _line(label: str, value: str, target: str, met: bool) -> None:
    print(f"{label:<104s} {value:>10s}   target {target:<11s} {'met' if met else 'NOT MET'}")


def _cpu_s() -> float:
    """CPU time of this process and of its reaped children (the solve's worker processes), s."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _best_of(fn, times: int = 3) -> tuple[float, float, object]:
    """Best wall time and best CPU time (this process and its workers) over ``times`` calls
    (s), and the last call's value.  Each value is dropped before the next call, so the
    allocator may reuse its memory, as in a loop of solves (the worker processes' shared
    outputs are fresh pages on every call)."""
    wall = cpu = np.inf
    value = None
    for _ in range(times):
        value = None
        t0, c0 = time.perf_counter(), _cpu_s()
        value = fn()
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, _cpu_s() - c0)
    return wall, cpu, value


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1_000_000, help="parameter sets in the vectorised solves")
    ap.add_argument("--repeat", type=int, default=3000, help="calls per scalar median")
    ap.add_argument("--workers", default=f"{os.cpu_count() or 1},1",
                    help="comma-separated worker counts for the vectorised solves")
    ap.add_argument("--times", type=int, default=5, help="calls per vectorised figure (the best is printed)")
    args = ap.parse_args()
    print(f"dws_nb {dws_nb.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
          f"{platform.machine()}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")

    # 1. scalar
    def full_solve():
        r = dws_nb.solve_paper(beta=-0.4)
        return [(a.unknowns, a.residual, a.points) for a in r.solutions]

    t_core = median_s(lambda: dws_nb.solve_paper(beta=-0.4), args.repeat) * 1e6
    t_full = median_s(full_solve, args.repeat) * 1e6
    _line(f"solve_paper(), scalar: status, unknowns, points, residual (median of {args.repeat})",
          f"{t_core:.1f} us", f"<= {TARGET_SCALAR_US:g} us", t_core <= TARGET_SCALAR_US)
    _line("  and every in-domain solution's unknowns, residual, points read",
          f"{t_full:.1f} us", f"<= {TARGET_SCALAR_US:g} us", t_full <= TARGET_SCALAR_US)

    # 2. warm-started scipy root along a sweep of the feasible range, against solve_paper
    sweep = np.linspace(-0.85, 0.2, 400)
    p0 = paper.resolve_params()

    def residual(x, b):  # the six equations in component form
        pts = _forward(_ops.SCALAR, dict(p0, beta=b), dict(zip(paper.UNKNOWNS, x)))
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

    def ours_along_sweep(every: bool) -> float:
        times, prev = [], None
        for b in sweep:
            t0 = time.perf_counter()
            r = dws_nb.solve_paper(beta=float(b), previous=prev)
            if every:
                [(a.unknowns, a.residual, a.points) for a in r.solutions]
            else:
                (r.unknowns, r.residual, r.points)
            times.append(time.perf_counter() - t0)
            prev = r.unknowns
        return float(np.median(times)) * 1e6

    t_root, worst = warm_root(residual)
    t_one = min(ours_along_sweep(False) for _ in range(3))
    t_every = min(ours_along_sweep(True) for _ in range(3))
    t_literal, worst_literal = warm_root(literal)
    print(f"warm-started scipy.optimize.root (hybr), six equations in component form, one solution per call: "
          f"{t_root:.1f} us/solve (max residual {worst:.1e})")
    print(f"warm-started scipy.optimize.root (hybr), the paper's matrix equations (paper.deqs): "
          f"{t_literal:.1f} us/solve (max residual {worst_literal:.1e})")
    print(f"solve_paper(previous=...) along the same sweep: chosen solution with points and residual "
          f"{t_one:.1f} us/solve, every solution's read {t_every:.1f} us/solve (medians)")
    _line("speed-up over that scipy root, chosen solution (as root gives one)", f"{t_root / t_one:.1f}x",
          f">= {TARGET_VS_ROOT:g}x", t_root / t_one >= TARGET_VS_ROOT)
    _line("speed-up over that scipy root, every in-domain solution read", f"{t_root / t_every:.1f}x",
          f">= {TARGET_VS_ROOT:g}x", t_root / t_every >= TARGET_VS_ROOT)

    # 3. vectorised
    beta = np.linspace(-1.2, 0.6, args.n)
    rng = np.random.default_rng(0)
    randoms = {q.name: np.clip(q.baseline + rng.uniform(-1, 1, args.n) * (q.high - q.low) * 0.05, q.low, q.high)
               for q in paper.PARAMETERS}
    dws_nb.solve_paper(beta=beta[:1000])
    worst = 0.0
    for workers in (int(w) for w in args.workers.split(",")):
        paper_solve.WORKERS = workers
        target = TARGET_PER_S_ONE_CORE if workers == 1 else TARGET_PER_S_ALL_CORES
        for label, kwargs, stress in ((f"beta sweep of {args.n:,}", {"beta": beta}, False),
                                      (f"{args.n:,} sets, all 22 random", randoms, True)):
            t, cpu, r = _best_of(lambda: dws_nb.solve_paper(**kwargs), args.times)
            worst = max(worst, float(np.nanmax(r.residual)))
            per_s = args.n / t
            how = ("1 process" if workers == 1 else f"{workers} processes" if _parallel.can_fork()
                   else f"WORKERS={workers} but no fork here: 1 process")
            # what the CPU time allows when every worker has a core of its own (on a shared
            # machine the wall time can be far from it; the target is on the wall time)
            bound = f"; {workers * args.n / cpu / 1e6:.2f}e6/s if idle" if workers > 1 else ""
            text = (f"vectorised, {label}, {how} "
                    f"({np.count_nonzero(r.ok) / args.n:.0%} assemble; CPU {cpu / args.n * 1e9:.0f} ns/solve{bound})")
            if not stress:
                _line(text, f"{per_s / 1e6:.2f}e6/s", f">= {target / 1e6:g}e6/s", per_s >= target)
            else:  # every element different: a stress case beyond the sweep
                print(f"{text:<104s} {per_s / 1e6:>8.2f}e6/s   stress case, no target "
                      f"({per_s / target:.0%} of the sweep's target)")
            r = None
    _line("max residual of the literal equations over the vectorised solves", f"{worst:.1e}",
          f"<= {TARGET_RESIDUAL:g}", worst <= TARGET_RESIDUAL)


if __name__ == "__main__":
    main()
