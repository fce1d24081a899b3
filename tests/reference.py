"""An independent second method for a hardpoint pose, shared by the tests and the benchmark."""

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

#: The points that move rigidly with the upright.
MOVING = ("lca_outer", "uca_outer", "tie_outer", "wheel_center", "spindle_point")


def least_squares_solver(d):
    """A plain rigid-body solve: the upright's rotation vector and translation (6 unknowns),
    five link lengths and the travel target (6 residuals), scipy least_squares."""
    L0 = d.lca_outer
    body = np.array([getattr(d, n) for n in MOVING]) - L0
    lengths = [np.linalg.norm(L0 - d.lca_front), np.linalg.norm(L0 - d.lca_rear),
               np.linalg.norm(d.uca_outer - d.uca_front), np.linalg.norm(d.uca_outer - d.uca_rear),
               np.linalg.norm(d.tie_outer - d.tie_inner)]

    def points(x):
        return Rotation.from_rotvec(x[:3]).apply(body) + L0 + x[3:]

    def residual(x, travel, rack):
        L, U, T, W, _ = points(x)
        tie_inner = d.tie_inner + np.array([0.0, rack, 0.0])
        return np.array([np.linalg.norm(L - d.lca_front) - lengths[0], np.linalg.norm(L - d.lca_rear) - lengths[1],
                         np.linalg.norm(U - d.uca_front) - lengths[2], np.linalg.norm(U - d.uca_rear) - lengths[3],
                         np.linalg.norm(T - tie_inner) - lengths[4], W[2] - d.wheel_center[2] - travel])

    def solve(travel, rack, x0):
        sol = least_squares(residual, x0, args=(travel, rack), method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
        return sol.x, points(sol.x), np.max(np.abs(residual(sol.x, travel, rack)))

    return solve
