"""Speed of the axle solver and sweeps: prints figures, asserts nothing.

    python benchmarks/bench_axle.py [--preset fs_front_axle] [--repeat 50]

1. a 161-point roll sweep with every output (``dws_nb.axle_sweep``), median over repeated
   calls (target <= 10 ms), and the solve alone;
2. a 121 x 61 heave x rack grid, axle poses per second: solve only, and every output into
   the table (target >= 1e5 axle poses/s);
3. the largest plane residual and corner residual of both (mm).
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

import dws_nb
from dws_nb.axle.model import AXLE_PRESET_RANGES, AXLE_PRESETS
from dws_nb.axle.solve import solve_axle

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import median_s  # noqa: E402


def best_s(fn, repeat: int = 3) -> float:
    out = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t0)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="fs_front_axle", choices=AXLE_PRESETS)
    ap.add_argument("--repeat", type=int, default=50)
    args = ap.parse_args()
    ax = dws_nb.load_axle_preset(args.preset)
    rng = AXLE_PRESET_RANGES[args.preset]
    print(f"dws_nb {dws_nb.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
          f"{platform.machine()}; axle preset {args.preset}: heave {rng['heave_mm']} mm, roll {rng['roll_deg']} deg, "
          f"rack {rng['rack_mm']} mm")

    roll = np.linspace(*rng["roll_deg"], 161)
    t_sweep = median_s(lambda: dws_nb.axle_sweep(ax, roll_deg=roll), args.repeat, warmup=5)
    t_solve = median_s(lambda: solve_axle(ax, 0.0, roll, 0.0), args.repeat, warmup=5)
    table = dws_nb.axle_sweep(ax, roll_deg=roll)
    pose = solve_axle(ax, 0.0, roll, 0.0)
    print(f"161-point roll sweep, all {len(table) - 5} outputs into the table (median of {args.repeat}): "
          f"{t_sweep * 1e3:6.2f} ms   (target <= 10 ms)")
    print(f"161-point roll sweep, solve only (median of {args.repeat}):                      {t_solve * 1e3:6.2f} ms; "
          f"largest plane residual {np.nanmax(pose.plane_residual_mm):.1e} mm, corner residual "
          f"{max(np.nanmax(pose.left.residual_mm), np.nanmax(pose.right.residual_mm)):.1e} mm")

    heave = np.linspace(*rng["heave_mm"], 121)
    rack = np.linspace(*rng["rack_mm"], 61)
    n = heave.size * rack.size
    H, R = (a.reshape(-1) for a in np.meshgrid(heave, rack))
    solve_axle(ax, H[:10], 0.0, R[:10])
    t_grid_solve = best_s(lambda: solve_axle(ax, H, 0.0, R))
    t_grid = best_s(lambda: dws_nb.axle_sweep(ax, heave_mm=heave, rack_mm=rack))
    grid = dws_nb.axle_sweep(ax, heave_mm=heave, rack_mm=rack)
    ok = int(np.count_nonzero(grid["status"] == "ok"))
    print(f"121 x 61 heave x rack grid, solve only:          {n / t_grid_solve:12,.0f} axle poses/s")
    print(f"121 x 61 heave x rack grid, all outputs (sweep): {n / t_grid:12,.0f} axle poses/s "
          f"({ok} of {n} ok, {len(grid)} columns)   (target >= 1e5/s)")


if __name__ == "__main__":
    main()
