"""Speed of the hardpoint solver, metrics and sweeps: prints figures, asserts nothing.

    python benchmarks/bench_hardpoints.py [--preset fs_front] [--grid 1001]

Each timed figure is the median wall time and, in brackets, the median CPU time of this
process (``time.process_time``: less sensitive to other work on a shared machine); the
load average is printed first.

1. a 161-point travel sweep with every output of CONVENTIONS.md (``dws_nb.sweep``),
   median over repeated calls (target <= 1 ms); the set-up of a new design (its
   construction: validation, which prepares the solver's model: its circles, the upper
   loop's interval and the reach at rack 0; target <= 1 ms), a new design's first sweep, and
   its travel and steer sweeps (161 points each: what the app's hardpoint tab solves after a
   hardpoint nudge);
1b. a 61-point steer sweep (rack -30..30 mm) at a travel where a few racks are out of
   reach, against 61 feasible rows of the same sweep, both on a design whose reaches are
   not yet cached (as after a hardpoint nudge) and cached: infeasible rows cost no more
   than feasible ones (target: ratio <= 1.5);
2. a travel x rack grid solved vectorised, poses per second, solve only and solve plus
   every output into the table (target >= 1e5 poses/s); and, reaches not cached, a 161 x 161
   grid (a reach per rack for 161 poses) and random (travel, rack) pairs, every rack
   distinct, so that each pose pays for the reach at its rack (target >= 2e4 poses/s; the
   reach per rack was about 0.1 ms, some 8e3 poses/s);
3. the same design solved point by point by a plain rigid-body ``scipy.optimize.least_squares``
   (the upright's rotation vector and translation; five link lengths and the travel target
   as residuals), warm-started from the previous point along the 161-point sweep, against
   the exact solver on the same points: time per pose, the ratio, and their largest
   disagreement (mm);
4. one pose with every output through the scalar (Python float) path.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path
import platform
import time

import numpy as np

import dws_nb
from dws_nb.corner import design as D
from dws_nb.corner import metrics as M
from dws_nb.corner import model as CM
from dws_nb.corner import solve as S

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent / "tests")]
from _timing import median_s  # noqa: E402
from reference import MOVING, least_squares_solver  # noqa: E402


def both_ms(fn, repeat: int, warmup: int = 20) -> str:
    """``fn``'s median wall time and, in brackets, its median CPU time (ms)."""
    return f"{median_s(fn, repeat, warmup) * 1e3:6.2f} ms ({median_s(fn, repeat, warmup, time.process_time) * 1e3:5.2f} CPU)"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="fs_front", choices=D.PRESETS)
    ap.add_argument("--grid", type=int, default=1001, help="travel and rack values of the grid (grid**2 poses)")
    ap.add_argument("--repeat", type=int, default=200)
    args = ap.parse_args()
    d = dws_nb.load_preset(args.preset)
    rng = D.PRESET_RANGES[args.preset]
    print(f"dws_nb {dws_nb.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
          f"{platform.machine()}; preset {args.preset}: travel {rng['travel_mm']} mm, rack {rng['rack_mm']} mm; "
          f"load average {os.getloadavg()[0]:.2f}")

    travel = np.linspace(*rng["travel_mm"], 161)
    keys = M.output_keys(d)
    print(f"161-point travel sweep, all {len(keys)} outputs into the table (median of {args.repeat}): "
          f"{both_ms(lambda: dws_nb.sweep(d, travel), args.repeat)}   (target <= 1 ms)")
    # a Design validates on construction, which prepares (and caches) its solver model: the
    # set-up of a new design is the construction itself (what a hardpoint nudge in the app pays)
    print(f"set-up of a new design, construction with model(design) (median of {args.repeat}): "
          f"{both_ms(lambda: dataclasses.replace(d), args.repeat)}   (target <= 1 ms)")
    print(f"a new design's set-up and first 161-point sweep (median of {args.repeat}):  "
          f"{both_ms(lambda: dws_nb.sweep(dataclasses.replace(d), travel), args.repeat)}")
    racks = np.linspace(*rng["rack_mm"], 161)

    def nudge():  # what the app's hardpoint tab solves after a hardpoint nudge: its two curves
        new = dataclasses.replace(d)
        dws_nb.sweep(new, travel)
        dws_nb.sweep(new, 0.0, racks)

    print(f"a new design's set-up, 161-point travel sweep and 161-point steer sweep (161 reaches; the app's "
          f"curves after a hardpoint nudge, median of {max(args.repeat // 4, 10)}): "
          f"{both_ms(nudge, max(args.repeat // 4, 10), warmup=3)}")
    steer(d, args.repeat)

    t_grid = np.linspace(*rng["travel_mm"], args.grid)
    r_grid = np.linspace(*rng["rack_mm"], args.grid)
    n = t_grid.size * r_grid.size
    T, R = np.meshgrid(t_grid, r_grid)
    S.solve(d, T[:2], R[:2])
    best_solve = best_table = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        pose = S.solve(d, T, R)
        best_solve = min(best_solve, time.perf_counter() - t0)
        t0 = time.perf_counter()
        table = dws_nb.sweep(d, t_grid, r_grid)
        best_table = min(best_table, time.perf_counter() - t0)
    ok = int(np.count_nonzero(pose.ok))
    print(f"{args.grid} x {args.grid} travel x rack grid, solve only:         {n / best_solve:12,.0f} poses/s "
          f"({ok} of {n} assemble, max residual {np.nanmax(pose.residual_mm):.1e} mm)")
    print(f"{args.grid} x {args.grid} travel x rack grid, all outputs (sweep): {n / best_table:12,.0f} poses/s "
          f"(table of {table.n_rows} rows x {len(table)} columns)   (target >= 1e5/s)")

    small_t, small_r = np.linspace(*rng["travel_mm"], 161), np.linspace(*rng["rack_mm"], 161)

    def small_grid():
        uncache(d)
        S.solve(d, *np.meshgrid(small_t, small_r))

    pairs = np.random.default_rng(1)
    tp, rp = pairs.uniform(*rng["travel_mm"], 16384), pairs.uniform(*rng["rack_mm"], 16384)

    def random_pairs():
        uncache(d)
        S.solve(d, tp, rp)

    for what, fn, n_poses in (("161 x 161 travel x rack grid, reaches not cached (161 reaches)", small_grid, 161 ** 2),
                              ("16384 random (travel, rack) pairs, every rack distinct (a reach each)", random_pairs,
                               tp.size)):
        wall, cpu = median_s(fn, 5, warmup=1), median_s(fn, 5, 1, time.process_time)
        print(f"{what}: {n_poses / wall:9,.0f} poses/s ({n_poses / cpu:,.0f} per CPU s)   (target >= 2e4/s)")
    uncache(d)

    solve_ls = least_squares_solver(d)
    order = np.argsort(np.abs(travel), kind="stable")  # outwards from the design, warm-started
    x = np.zeros(6)
    ls_points = np.empty((travel.size, len(MOVING), 3))
    t0 = time.perf_counter()
    for i in order:
        x, P, _ = solve_ls(float(travel[i]), 0.0, x if travel[i] != 0.0 else np.zeros(6))
        ls_points[i] = P
    t_ls = (time.perf_counter() - t0) / travel.size
    t_ours_pose = median_s(lambda: S.solve(d, travel, 0.0), args.repeat) / travel.size
    ours = S.solve(d, travel, 0.0)
    diff = max(float(np.max(np.abs(ours.points[nm] - ls_points[:, j]))) for j, nm in enumerate(MOVING))
    print(f"scipy least_squares rigid-body solve, per point (warm-started):  {t_ls * 1e6:9.1f} us/pose")
    print(f"dws_nb exact solver on the same 161 points (one vectorised call): {t_ours_pose * 1e6:9.2f} us/pose")
    print(f"speed-up over least_squares: {t_ls / t_ours_pose:,.0f}x; solutions agree to {diff:.1e} mm")

    t_one = median_s(lambda: M.compute(S.solve(d, 12.5, 3.0)), args.repeat)
    print(f"one pose, every output, scalar path (median of {args.repeat}): {t_one * 1e6:8.1f} us "
          f"(least_squares / this: {t_ls / t_one:.0f}x)")


def uncache(d) -> None:
    """Forget the reaches of ``d`` and their rack-independent samples (as for a new design;
    a solver without these caches: nothing to forget)."""
    m = CM.model(d)
    for name in ("reaches", "samples"):
        getattr(m, name, {}).clear()


def steer(d, repeat: int) -> None:
    """A 61-point steer sweep with a few racks out of reach against the same number of
    feasible rows (its feasible racks, repeated), cold (reaches not cached) and warm."""
    racks = np.linspace(-30.0, 30.0, 61)
    counts = {}
    for t in np.arange(0.0, 301.0, 1.0):
        for travel in (t, -t):
            counts[travel] = int(np.count_nonzero(~S.solve(d, travel, racks).ok))
    some = [t for t, n in counts.items() if 0 < n < racks.size]
    if not some:
        print("steer sweep: no travel within +-300 mm has both feasible and infeasible racks; skipped")
        return
    hard = min(some, key=lambda t: (abs(counts[t] - 3), abs(t)))
    feasible = np.resize(racks[S.solve(d, hard, racks).ok], racks.size)
    def cold(r):
        def run():
            uncache(d)
            S.solve(d, hard, r)
        return median_s(run, max(repeat // 4, 10), warmup=3)

    warm = lambda r: median_s(lambda: S.solve(d, hard, r), repeat)  # noqa: E731
    t_bad_cold, t_ok_cold, t_bad, t_ok = cold(racks), cold(feasible), warm(racks), warm(feasible)
    print(f"61-point steer sweep (rack -30..30 mm) at travel {hard:g} mm, {counts[hard]} racks out of reach, vs "
          f"61 feasible rows of it:\n  reaches not cached: {t_bad_cold * 1e3:6.2f} vs {t_ok_cold * 1e3:6.2f} ms, "
          f"ratio {t_bad_cold / t_ok_cold:4.2f}   (target <= 1.5)\n  reaches cached:     {t_bad * 1e3:6.2f} vs "
          f"{t_ok * 1e3:6.2f} ms, ratio {t_bad / t_ok:4.2f}   (target <= 1.5)")
    t_zero = median_s(lambda: S.solve(d, 0.0, racks), repeat)
    print(f"  (the same racks at travel 0, reaches cached: {t_zero * 1e3:6.2f} ms)")


if __name__ == "__main__":
    main()
