"""Speed of the exact sensitivities and of the optimiser: prints figures, asserts nothing.

    python benchmarks/bench_sensitivity.py [--preset fs_front] [--repeat 50]

1. the full matrix (every output x every hardpoint coordinate) at 161 travel points,
   ``dws_nb.sensitivity`` (solve included), median over repeated calls (target <= 20 ms);
2. the bump-steer example of docs/USER_GUIDE.md: fs_front, bump steer -> 0 over +-30 mm,
   tie_inner y and z free in a +-40 mm box, ``dws_nb.optimize`` on the analytic Jacobian,
   wall time to convergence (target <= 1 s); and a larger task (three targets, six free
   coordinates);
3. each time the same least-squares problem (same residuals, bounds, x_scale and
   tolerances) driven by ``scipy.optimize.least_squares`` with its own finite-difference
   Jacobian of the exact solver (``jac="2-point"``), side by side: time, evaluations, final
   cost, the ratio.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

import dws_nb
from dws_nb.corner import design as D
from dws_nb.corner import optimize as O

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE)]
from _timing import median_s  # noqa: E402

TRAVEL = np.arange(-30.0, 31.0, 5.0).tolist()
#: (name, targets, free, box half-width mm) of the optimisations timed, on fs_front
PROBLEMS = [
    ("bump-steer example (USER_GUIDE), tie_inner yz, 2 free",
     [{"output": "bump_steer_deg_per_mm", "travel_mm": TRAVEL, "value": 0.0, "tol": 2e-4}], {"tie_inner": "yz"}, 40.0),
    ("bump steer 0 + roll centre 40 mm + camber gain -0.02 deg/mm, 6 free (tie_inner yz, arm pivots z)",
     [{"output": "bump_steer_deg_per_mm", "travel_mm": TRAVEL, "value": 0.0, "tol": 2e-4},
      {"output": "roll_center_z_mm", "value": 40.0, "weight": 0.01},
      {"output": "camber_gain_deg_per_mm", "travel_mm": [-20, 0, 20], "value": -0.02, "weight": 10.0}],
     {"tie_inner": "yz", "uca_front": "z", "uca_rear": "z", "lca_front": "z", "lca_rear": "z"}, 25.0),
]


def _best_of(fn, n: int = 5) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="fs_front", choices=D.PRESETS)
    ap.add_argument("--repeat", type=int, default=50)
    args = ap.parse_args()
    d = dws_nb.load_preset(args.preset)
    rng = D.PRESET_RANGES[args.preset]
    print(f"dws_nb {dws_nb.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
          f"{platform.machine()}; preset {args.preset}")

    travel = np.linspace(*rng["travel_mm"], 161)
    S = dws_nb.sensitivity(d, travel)
    n_out, n_coord = len(S), 3 * len(S.points)
    t = median_s(lambda: dws_nb.sensitivity(d, travel), args.repeat, warmup=5)
    best, _ = _best_of(lambda: dws_nb.sensitivity(d, travel), args.repeat)
    print(f"full matrix, {n_out} outputs x {n_coord} coordinates at 161 travel points, solve included: median of "
          f"{args.repeat} {t * 1e3:6.2f} ms, best {best * 1e3:6.2f} ms   (target <= 20 ms)")

    fs = dws_nb.load_preset("fs_front")
    for name, targets, free_spec, bound in PROBLEMS:
        compare(fs, name, targets, free_spec, bound)


def compare(design, name: str, targets, free_spec, bound: float) -> None:
    """One optimisation on the analytic Jacobian, then the same least-squares problem (the same
    residuals from the exact solver, bounds, scaling, tolerances) on scipy's finite differences."""
    t_an, r = _best_of(lambda: dws_nb.optimize(design, targets, free_spec, bound))
    print(f"{name}:\n  analytic Jacobian (dws_nb.optimize):        {t_an * 1e3:8.1f} ms, {r.evaluations:3d} "
          f"evaluations, status {r.status}, cost {r.cost:.4e}   (target <= 1 s)")
    prob = O._Problem(design, O.parse_targets(targets, design), O.parse_free(free_spec, design), None)
    box = O.parse_bounds(bound, prob.free)

    def residual(x):  # the same residuals (the exact solver's outputs), without their Jacobian
        return prob.evaluate(x)[0]

    def fd_run():
        return least_squares(residual, np.zeros(len(prob.free)), jac="2-point", bounds=(-box, box), method="trf",
                             x_scale="jac", ftol=O.LSQ_TOL, xtol=O.LSQ_TOL, gtol=O.LSQ_TOL,
                             max_nfev=O.MAX_EVALUATIONS)

    t_fd, res = _best_of(fd_run)
    moved = np.array([r.moved[f"{p}:{'xyz'[a]}"] for p, a in prob.free])
    print(f"  finite-difference Jacobian of the solver: {t_fd * 1e3:8.1f} ms, {res.nfev:3d} residual evaluations "
          f"+ {res.njev * len(prob.free)} for {res.njev} Jacobians, cost {res.cost:.4e}, end point "
          f"{np.abs(res.x - moved).max():.2e} mm from the analytic run")
    print(f"  ratio finite-difference / analytic: {t_fd / t_an:.2f}x")


if __name__ == "__main__":
    main()
