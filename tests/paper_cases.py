"""The paper's singular parameter sets, shared by the tests of its kernels (test_paper, test_paper_scalar)."""

import numpy as np

import dws_nb


def toggle_beta() -> float:
    """The largest ``beta`` at which the upper loop still closes: its toggle (bisection)."""
    lo, hi = 0.25, 0.4
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if dws_nb.solve_paper(beta=mid).status == "infeasible" else (mid, hi)
    return lo


def singular_cases() -> list[dict]:
    """Overrides of Table 2 where a kernel takes its singular branches."""
    base = dws_nb.solve_paper()
    u = (base.points["UprightU"] - base.points["UprightL"]) / 1.2
    on_axis = float(np.linalg.norm(base.points["UprightL"] + 0.6 * u - base.points["Rodin"]))
    return [
        {"beta": toggle_beta()},  # upper loop at a toggle
        {"beta": 0.0, "xUprightU": 2.0},  # upright vertical: gimbal lock
        {"yUprightS": 0.0, "zUprightS": 0.0, "xRodout": on_axis},  # steering point on the upright's axis
        {"xUprightU": 0.0},  # no upright
    ]
