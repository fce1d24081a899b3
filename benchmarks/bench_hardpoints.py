"""Speed of the hardpoint solver, metrics and sweeps: prints figures, asserts nothing.

    python benchmarks/bench_hardpoints.py [--preset fs_front] [--grid 1001]

1. a 161-point travel sweep with every output of CONVENTIONS.md (``dws_nb.sweep``),
   median over repeated calls (target <= 5 ms);
2. a travel x rack grid solved vectorised, poses per second, solve only and solve plus
   every output into the table (target >= 1e5 poses/s);
3. the same design solved point by point by a plain rigid-body ``scipy.optimize.least_squares``
   (the upright's rotation vector and translation; five link lengths and the travel target
   as residuals), warm-started from the previous point along the 161-point sweep, against
   the exact solver on the same points: time per pose, the ratio, and their largest
   disagreement (mm);
4. one pose with every output through the scalar (Python float) path.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
import platform
import time

import numpy as np

import dws_nb
from dws_nb.corner import design as D
from dws_nb.corner import metrics as M
from dws_nb.corner import solve as S

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent / "tests")]
from _timing import median_s  # noqa: E402
from reference import MOVING, least_squares_solver  # noqa: E402

def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="fs_front", choices=D.PRESETS)
    ap.add_argument("--grid", type=int, default=1001, help="travel and rack values of the grid (grid**2 poses)")
    ap.add_argument("--repeat", type=int, default=200)
    args = ap.parse_args()
    d = dws_nb.load_preset(args.preset)
    rng = D.PRESET_RANGES[args.preset]
    print(f"dws_nb {dws_nb.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
          f"{platform.machine()}; preset {args.preset}: travel {rng['travel_mm']} mm, rack {rng['rack_mm']} mm")

    travel = np.linspace(*rng["travel_mm"], 161)
    keys = M.output_keys(d)
    t_sweep = median_s(lambda: dws_nb.sweep(d, travel), args.repeat)
    print(f"161-point travel sweep, all {len(keys)} outputs into the table (median of {args.repeat}): "
          f"{t_sweep * 1e3:6.2f} ms   (target <= 5 ms)")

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


if __name__ == "__main__":
    main()
