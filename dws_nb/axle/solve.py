"""Axle motions solved exactly: heave, body roll and rack, vectorised.

Inputs (CONVENTIONS.md, "Axle motions"): ``heave_mm`` (+ = both wheels up towards the
body), ``roll_deg`` (ISO 8855 roll angle of the body relative to the ground, + = left side
up; radians inside) and ``rack_mm`` (+ = both ``tie_inner`` points towards +y; no effect
on a rear axle, whose toe links are fixed to the chassis).  The chassis is held still and
the ground moves (the corner's convention).

1. **Heave and rack** (``roll_deg = 0``): each wheel's travel is ``heave_mm``, both
   corners solved at that travel and the rack exactly (:func:`dws_nb.corner.solve.solve`).
   The two contact patches C_L0, C_R0 of this *reference pose* define the ground line in
   front view; its roll ``psi_ref = atan2(-(C_L0 - C_R0)_z, (C_L0 - C_R0)_y)`` is 0 for a
   symmetric axle at rack 0 (steering or an asymmetric axle may tilt it).
2. **Roll**: the body rolls by ``roll`` relative to that ground: in body axes the ground
   plane's normal is ``n = (0, sin psi, cos psi)`` with ``psi = psi_ref + roll``, and the
   mean travel stays ``heave_mm``.  The two travels solve ``t_L + t_R = 2 heave`` and
   ``n . (C_L(t_L) - C_R(t_R)) = 0`` (both contact patches on one plane of normal n),
   exactly, not small-angle: a Newton iteration on ``t_L`` with the analytic rate
   ``n . (dC_L/dt + dC_R/dt)`` (:func:`dws_nb.corner.metrics.contact_rates`), from the
   second step on to the root of the cubic Hermite through the last two iterates, each
   evaluation the corner solver's exact travel solve, to :data:`PLANE_TOL_MM`.  A step
   that leaves the assembled range is halved; a roll the wheels cannot reach is reported
   infeasible with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._status import STATUS_INFEASIBLE, STATUS_OK, STATUS_SINGULAR, StatusMixin
from ..corner.metrics import contact_rates
from ..corner.result import CornerPose, message_at
from ..corner.solve import solve
from ..geometry import as_finite
from .model import Axle

Array = NDArray[np.float64]

__all__ = ["AxlePose", "solve_axle", "PLANE_TOL_MM", "MAX_ROLL_STEPS"]

#: The roll is solved when |n . (C_L - C_R)| <= this (mm): each contact patch is then
#: within half of it of the ground plane through their midpoint.
PLANE_TOL_MM = 1e-9
#: Newton steps (each a corner solve per side) before a roll is reported out of reach;
#: from the reference pose 3 or 4 suffice.
MAX_ROLL_STEPS = 20
#: Newton steps that leave the assembled range are halved, at most this many times per
#: row in all (a 1/4096 step): a row still short of the plane then is out of reach.
MAX_HALVINGS = 12
#: From the second roll step on, the step goes to the root of the cubic Hermite through
#: the last two iterates (values and rates), found by this many Newton steps on the cubic,
#: and is kept only if it differs from Newton's by at most this fraction of it.
HERMITE_ITERATIONS = 3
HERMITE_TRUST = 0.5
#: The most axle poses one call may solve.
MAX_POSES = 5_000_000

# why an axle pose is infeasible (besides a corner that is)
_NONE, _CORNER, _UNREACHED = 0, 1, 2


@dataclass(frozen=True, eq=False)
class AxlePose(StatusMixin):
    """Both corners solved at one set of axle motions, flattened to ``(n,)`` rows.

    Attributes
    ----------
    axle : the :class:`~dws_nb.axle.model.Axle`.
    heave_mm, roll_deg, rack_mm : ``(n,)`` the inputs, broadcast and flattened (row-major).
    left, right : :class:`~dws_nb.corner.result.CornerPose` ``(n,)`` of each corner, at
        its wheel's travel (``left.travel_mm``) and the rack.
    body_roll_rad : ``(n,)`` psi, the body's roll relative to the ground plane (rad, + =
        left side up): ``roll_ref_rad + radians(roll_deg)``.
    roll_ref_rad : ``(n,)`` psi_ref, the roll of the reference (heave and rack) pose.
    ground_normal : ``(n, 3)`` unit normal of the ground plane in body axes, (0, sin psi, cos psi).
    plane_residual_mm : ``(n,)`` |n . (C_L - C_R)| / 2, each contact patch's distance from
        the ground plane through their midpoint (NaN where a corner does not assemble).
    status_code : ``(n,)`` int8, 0 ok, 1 infeasible (a corner does not assemble, or the
        roll is beyond the wheels' reach), 2 singular (a corner at a toggle).
    """

    axle: Axle
    heave_mm: Array
    roll_deg: Array
    rack_mm: Array
    left: CornerPose
    right: CornerPose
    body_roll_rad: Array
    roll_ref_rad: Array
    ground_normal: Array
    plane_residual_mm: Array
    status_code: Array
    _fail: Array

    def message_at(self, i: int) -> str:
        """Why row ``i`` is what it is ('' when it assembles)."""
        code = int(self.status_code[i])
        if code == STATUS_OK:
            return ""
        parts = []
        for name, pose in (("left", self.left), ("right", self.right)):
            if int(pose.status_code[i]) != STATUS_OK:
                parts.append(f"{name} corner: {message_at(pose, (i,))}")
        if int(self._fail[i]) == _UNREACHED:
            parts.append(f"the roll of {self.roll_deg[i]:.6g} deg at heave {self.heave_mm[i]:.6g} mm is beyond the "
                         f"wheels' reach: no travels with both contact patches on the rolled ground plane assemble "
                         f"(closest: {2.0 * self.plane_residual_mm[i]:.3g} mm apart across it)")
        return "; ".join(parts)


def _inputs(heave_mm, roll_deg, rack_mm) -> tuple[Array, Array, Array]:
    vals = [as_finite(v, n) for v, n in ((heave_mm, "heave_mm"), (roll_deg, "roll_deg"), (rack_mm, "rack_mm"))]
    try:
        shape = np.broadcast_shapes(*(v.shape for v in vals))
    except ValueError:
        raise ValueError("heave_mm " f"{vals[0].shape}, roll_deg {vals[1].shape} and rack_mm {vals[2].shape} "
                         "do not broadcast") from None
    n = int(np.prod(shape))
    if n > MAX_POSES:
        raise ValueError(f"the inputs broadcast to {n} axle poses; at most {MAX_POSES} are allowed")
    if np.any(np.abs(vals[1]) >= 90.0):
        raise ValueError(f"roll_deg must be between -90 and 90 degrees, got {roll_deg!r}")
    return tuple(np.ascontiguousarray(np.broadcast_to(v, shape), dtype=np.float64).reshape(-1) for v in vals)


def _yz_dot(n: Array, a: Array) -> Array:
    return n[:, 1] * a[:, 1] + n[:, 2] * a[:, 2]


def _hermite_step(t1: Array, g1: Array, d1: Array, t0: Array, g0: Array, d0: Array) -> Array:
    """The step from ``t1`` to the root near it of the cubic through (t0, g0, g0') and
    (t1, g1, g1'), the values and rates at the last two iterates: far more accurate than
    Newton's after a long step (its error goes as the fourth derivative times
    (t1 - t0)^2 (t - t1)^2).  Newton's step wherever the cubic's root is not within
    :data:`HERMITE_TRUST` of it."""
    newton = -g1 / d1
    u = t0 - t1
    ok = np.abs(u) > 0.0
    u = np.where(ok, u, 1.0)
    a = (g0 - g1 - d1 * u) / (u * u)
    b = (d0 - d1) / u
    c3 = (b - 2.0 * a) / u
    c2 = 3.0 * a - b
    x = newton
    for _ in range(HERMITE_ITERATIONS):
        x = x - (g1 + x * (d1 + x * (c2 + x * c3))) / (d1 + x * (2.0 * c2 + 3.0 * x * c3))
    good = ok & np.isfinite(x) & (np.abs(x - newton) <= HERMITE_TRUST * np.abs(newton))
    return np.where(good, x, newton)


def solve_axle(ax: Axle, heave_mm: ArrayLike = 0.0, roll_deg: ArrayLike = 0.0, rack_mm: ArrayLike = 0.0) -> AxlePose:
    """Solve both corners of ``ax`` at heave, roll and rack (see the module docstring).

    Parameters
    ----------
    ax : Axle
    heave_mm : float or array, mm, + = both wheels up (the mean of the two travels).
    roll_deg : float or array, deg in (-90, 90), + = left side up (ISO 8855), relative to
        the reference pose's ground.
    rack_mm : float or array, mm, + = towards +y (both ``tie_inner`` points).
        The three broadcast together; the result is flattened row-major to ``(n,)``.

    Returns
    -------
    AxlePose
        Every row solved on its own (no dependence on the order of the inputs).

    Raises
    ------
    ValueError
        ``ax`` is not an Axle, or an input is not finite, out of range or does not broadcast.
    """
    if not isinstance(ax, Axle):
        raise ValueError(f"ax must be a dws_nb Axle, got {type(ax).__name__}")
    h, phi_deg, rack = _inputs(heave_mm, roll_deg, rack_mm)
    left, right = ax.corners
    with np.errstate(divide="ignore", invalid="ignore"):
        pl, pr = solve(left, h, rack), solve(right, h, rack)
        d = pl.contact_patch - pr.contact_patch
        psi_ref = np.arctan2(-d[:, 2], d[:, 1])
        psi = psi_ref + np.radians(phi_deg)
        n_vec = np.stack([np.zeros_like(psi), np.sin(psi), np.cos(psi)], axis=-1)
        t_left = h.copy()
        ok_ref = pl.ok & pr.ok
        halvings = np.zeros(h.shape, dtype=np.int64)
        g = _yz_dot(n_vec, d)
        todo = ok_ref & ~(np.abs(g) <= PLANE_TOL_MM)
        prev = None
        for _ in range(MAX_ROLL_STEPS):
            if not todo.any():
                break
            rl, rr = contact_rates(pl)["contact_patch"], contact_rates(pr)["contact_patch"]
            gp = _yz_dot(n_vec, rl) + _yz_dot(n_vec, rr)
            step = -g / gp if prev is None else _hermite_step(t_left, g, gp, *prev)
            prev = (t_left.copy(), g.copy(), gp)
            step = np.where(todo, step, 0.0)
            bad = todo & ~np.isfinite(step)  # a toggle: no rate to step with
            todo &= ~bad
            step[bad] = 0.0
            while True:
                trial = t_left + step
                ql, qr = solve(left, trial, rack), solve(right, 2.0 * h - trial, rack)
                fine = ql.ok & qr.ok
                retry = todo & ~fine & (halvings < MAX_HALVINGS)
                if not retry.any():
                    break
                halvings[retry] += 1
                step[retry] *= 0.5
            todo &= fine
            t_left = np.where(todo, trial, t_left)
            pl, pr = ql, qr
            d = pl.contact_patch - pr.contact_patch
            g = np.where(fine, _yz_dot(n_vec, d), g)
            todo &= ~(np.abs(g) <= PLANE_TOL_MM)
        # rows that stopped early were re-solved at their last accepted travel: make sure
        # the poses returned are at t_left (the loop's last solve may hold a rejected trial)
        if not np.array_equal(np.asarray(pl.travel_mm), t_left):
            pl, pr = solve(left, t_left, rack), solve(right, 2.0 * h - t_left, rack)
            d = pl.contact_patch - pr.contact_patch
            g = _yz_dot(n_vec, d)
    residual = np.abs(g) / 2.0
    corner_bad = ~(pl.ok & pr.ok)
    unreached = ~corner_bad & ~(np.abs(g) <= PLANE_TOL_MM)
    fail = np.where(corner_bad, _CORNER, np.where(unreached, _UNREACHED, _NONE)).astype(np.int8)
    singular = (np.asarray(pl.status_code) == STATUS_SINGULAR) | (np.asarray(pr.status_code) == STATUS_SINGULAR)
    code = np.where(fail != _NONE, STATUS_INFEASIBLE, np.where(singular, STATUS_SINGULAR, STATUS_OK)).astype(np.int8)
    residual = np.where(corner_bad, np.nan, residual)
    return AxlePose(axle=ax, heave_mm=h, roll_deg=phi_deg, rack_mm=rack, left=pl, right=pr, body_roll_rad=psi,
                    roll_ref_rad=psi_ref, ground_normal=n_vec, plane_residual_mm=residual, status_code=code,
                    _fail=fail)
