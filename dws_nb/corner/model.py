"""The hardpoint corner, prepared for solving: circles, branch signs, upright-local
coordinates, the start table, and the solver's named tolerances.

See :mod:`dws_nb.corner.solve` for the method."""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
import math
import weakref
from typing import TYPE_CHECKING, Mapping

import numpy as np
from numpy.typing import NDArray

from .. import _ops as V
from .kinematics import _kinematics

if TYPE_CHECKING:
    from .design import Design

Array = NDArray[np.float64]


Array = NDArray[np.float64]


#: The travel target is met to this (mm): |W_z - W_z,design - travel_mm| <= it.
TRAVEL_TOL_MM = 1e-9
#: A closed loop is at a toggle (status ``singular``) when the length it must reach is
#: within this of its shortest or longest reach (mm).
TOGGLE_TOL_MM = 1e-6
#: The wheel centre's vertical velocity (mm per rad of the lower arm) below which the
#: travel is at an extremum and cannot drive the linkage.
MIN_TRAVEL_RATE_MM_PER_RAD = 1e-9
#: The safeguarded Newton iteration stops (unreachable) when its bracket on the lower
#: arm's angle is narrower than this (rad) ...
BRACKET_TOL_RAD = 1e-13
#: ... or after this many steps (never reached in practice: bisection halves a 2 pi bracket
#: to BRACKET_TOL_RAD in 46 steps).
MAX_STEPS = 200
#: Lower-arm angles tabulated (rad, over [-pi, pi]) at rack 0 for the starting guesses.
TABLE_POINTS = 2401
#: How far beyond the rack-0 run of the design's branch (rad of the lower arm) the travel
#: root is searched at other racks.
BRACKET_MARGIN_RAD = 0.1
#: A travel root is accepted when the linkage closes and the travel rises with the lower
#: arm's angle at these fractions of the way from the design angle to it (else the root
#: lies beyond a fold of the travel, not connected to the design, and the search is redone
#: short of the fold, at most MAX_FOLD_CHECKS times).
FOLD_CHECK_FRACTIONS = (0.25, 0.5, 0.75)
MAX_FOLD_CHECKS = 8
#: Below this sine the design's two roots of a loop are one (a toggle at the design position).
MIN_ROOT_SINE = 1e-9
#: Below this ratio of the wheel centre's vertical speed to the lower arm's outer joint's,
#: travel cannot drive the design (mm/mm).
MIN_DESIGN_RATE = 1e-6
#: Elements solved per block in array mode: cache-sized blocks run ~10x faster per
#: element than million-element arrays.
CHUNK = 16384



# --------------------------------------------------------------------------------------
# The design, prepared: circles, branch signs, upright-local coordinates, start table
# --------------------------------------------------------------------------------------


def _t(a) -> V.Vec:
    return (float(a[0]), float(a[1]), float(a[2]))


@dataclass(frozen=True, eq=False)
class _Model:
    design_ref: "weakref.ref[Design]"  # weak: the cache below must not keep its key alive
    side: float
    c_l: V.Vec
    e1_l: V.Vec
    e2_l: V.Vec
    k_l: V.Vec  # e1_l x e2_l: + theta turns the arm towards bump
    r_l: float
    c_u: V.Vec
    e1_u: V.Vec
    e2_u: V.Vec
    k_u: V.Vec
    r_u: float
    s_u: float  # the design's root of the upper loop
    l_ul: float  # |uca_outer - lca_outer|
    tie_inner: V.Vec
    rack_gain: float  # tie_inner's y displacement per mm of rack: 1 front (rack), 0 rear (toe link)
    l_t: float  # tie rod length
    t_ax: float  # tie_outer along L->U from L
    rho_t: float  # tie_outer's distance from the axis L-U
    s_t: float  # the design's root of the tie-rod loop
    local: Mapping[str, V.Vec]  # upright points (and the spin axis "a") in the frame (e, g, h) at L
    damper: tuple | None  # (body, coordinates) of damper_outer
    damper_chassis: V.Vec | None
    radius: float
    W0: V.Vec
    C0: V.Vec  # design contact patch; the ground is z = C0_z
    table: tuple = field(default=())  # theta_k, z_k, dtheta/dz_k (rack 0), bracket

    @property
    def design(self) -> Design:
        return self.design_ref()


_MODELS: "weakref.WeakKeyDictionary[Design, _Model]" = weakref.WeakKeyDictionary()


def model(design: Design) -> _Model:
    """The prepared model of ``design`` (cached per design object); the callers check it
    is a :class:`~dws_nb.corner.design.Design`."""
    m = _MODELS.get(design)
    if m is None:
        m = _prepare(design)
        _MODELS[design] = m
    return m


def _circle(front, rear, outer):
    k = (rear - front) / np.linalg.norm(rear - front)
    c = front + np.dot(outer - front, k) * k
    r = float(np.linalg.norm(outer - c))
    e1 = (outer - c) / r
    return c, e1, np.cross(k, e1), k, r


def _prepare(d: Design) -> _Model:
    c_l, e1_l, e2_l, k_l, r_l = _circle(d.lca_front, d.lca_rear, d.lca_outer)
    c_u, e1_u, e2_u, k_u, r_u = _circle(d.uca_front, d.uca_rear, d.uca_outer)
    L0, U0, T0 = d.lca_outer, d.uca_outer, d.tie_outer
    e0 = (U0 - L0) / np.linalg.norm(U0 - L0)
    q = T0 - L0
    t_ax = float(np.dot(q, e0))
    qr = q - t_ax * e0
    rho_t = float(np.linalg.norm(qr))
    g0 = qr / rho_t
    h0 = np.cross(e0, g0)
    frame = np.array([e0, g0, h0])
    local = {"W": _t(frame @ (d.wheel_center - L0)), "S": _t(frame @ (d.spindle_point - L0)),
             "a": _t(frame @ d.spin_axis)}
    # the design's roots: which side of each circle/sphere intersection it assembles on
    p = (c_u - L0) - np.dot(c_u - L0, k_u) * k_u
    s_u = float(np.dot(e1_u, np.cross(k_u, p / np.linalg.norm(p))))
    dT = (L0 + t_ax * e0) - d.tie_inner
    pT = dT - np.dot(dT, e0) * e0
    s_t = float(np.dot(g0, np.cross(e0, pT / np.linalg.norm(pT))))
    if abs(s_u) < MIN_ROOT_SINE or abs(s_t) < MIN_ROOT_SINE:  # design.py rejects these first; kept as a guard
        raise ValueError("invalid design: a loop is at a toggle at the design position")
    a0 = d.spin_axis
    down = np.array([0.0, 0.0, -1.0]) + a0[2] * a0
    C0 = d.wheel_center + d.loaded_radius * down / np.linalg.norm(down)
    args = dict(design_ref=weakref.ref(d), side=float(d.side),
                c_l=_t(c_l), e1_l=_t(e1_l), e2_l=_t(e2_l), k_l=_t(k_l), r_l=r_l,
                c_u=_t(c_u), e1_u=_t(e1_u), e2_u=_t(e2_u), k_u=_t(k_u), r_u=r_u, s_u=math.copysign(1.0, s_u),
                l_ul=float(np.linalg.norm(U0 - L0)), tie_inner=_t(d.tie_inner),
                rack_gain=0.0 if d.is_rear else 1.0,
                l_t=float(np.linalg.norm(T0 - d.tie_inner)), t_ax=t_ax, rho_t=rho_t, s_t=math.copysign(1.0, s_t),
                local=local, damper=None, damper_chassis=None if not d.has_damper else _t(d.damper_chassis),
                radius=d.loaded_radius, W0=_t(d.wheel_center), C0=_t(C0))
    m = _Model(**args)
    rate = _kinematics(V.SCALAR, m, 0.0, 0.0)["vWz"]
    if abs(rate) < MIN_DESIGN_RATE * r_l:
        raise ValueError("invalid design: hardpoints.lca_outer: the wheel centre does not move vertically when the "
                         "lower arm turns at the design position, so travel cannot drive the linkage")
    if rate < 0.0:  # orient theta so that + is bump
        e2_l, k_l = -e2_l, -k_l
        args.update(e2_l=_t(e2_l), k_l=_t(k_l))
    if d.has_damper:
        D0 = d.damper_outer
        if d.damper_outer_on == "upright":
            args["damper"] = ("upright", _t(frame @ (D0 - L0)))
        else:  # coordinates along (axis, e1, e2) of the arm's circle, e2 = axis x e1
            c, e1, e2, k = (c_l, e1_l, e2_l, k_l) if d.damper_outer_on == "lca" else (c_u, e1_u, e2_u, k_u)
            args["damper"] = (d.damper_outer_on, (float(np.dot(D0 - c, k)), float(np.dot(D0 - c, e1)),
                                                  float(np.dot(D0 - c, e2))))
    m = _Model(**args)
    return _Model(**args, table=_start_table(m))


def _start_table(m: _Model) -> tuple:
    """At rack 0: the lower-arm angles of the design's branch where the linkage closes and
    the wheel centre rises with theta (the run containing the design), their travel and
    d theta / d travel, for Hermite starting guesses; and the bracket just outside the run."""
    theta = np.linspace(-np.pi, np.pi, TABLE_POINTS)
    theta[TABLE_POINTS // 2] = 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        k = _kinematics(V.ARRAY, m, theta, np.zeros_like(theta))
    good = k["feasible"] & (k["vWz"] > MIN_TRAVEL_RATE_MM_PER_RAD)
    i0 = TABLE_POINTS // 2
    lo = i0
    while lo > 0 and good[lo - 1]:
        lo -= 1
    hi = i0
    while hi < TABLE_POINTS - 1 and good[hi + 1]:
        hi += 1
    if hi - lo < 2:
        raise ValueError("invalid design: the linkage moves less than "
                         f"{2 * np.pi / (TABLE_POINTS - 1):.2g} rad of the lower arm about the design position "
                         "before a loop toggles or the travel turns back")
    sl = slice(lo, hi + 1)
    z = k["W"][2][sl] - m.W0[2]
    th = theta[sl]
    dth = 1.0 / k["vWz"][sl]
    # the search may go a little beyond the rack-0 run: at another rack the travel turns back
    # or the tie rod toggles a little later; not further, so that bisection cannot land on a
    # part of the branch that is not connected to the design's
    bracket = (max(float(theta[lo]) - BRACKET_MARGIN_RAD, -np.pi), min(float(theta[hi]) + BRACKET_MARGIN_RAD, np.pi))
    return th, z, dth, bracket, th.tolist(), z.tolist(), dth.tolist()


def _guess(o, m: _Model, travel):
    """Starting lower-arm angle for a travel target: cubic Hermite inverse interpolation of
    the rack-0 table (clamped to its ends)."""
    th, z, dth, _, th_l, z_l, dth_l = m.table
    if o.is_array:
        j = np.clip(np.searchsorted(z, travel) - 1, 0, len(z) - 2)
        z0, z1, t0, t1, s0, s1 = z[j], z[j + 1], th[j], th[j + 1], dth[j], dth[j + 1]
        hz = z1 - z0
        t = np.clip((travel - z0) / hz, 0.0, 1.0)
    else:
        j = min(max(bisect.bisect_left(z_l, travel) - 1, 0), len(z_l) - 2)
        z0, z1, t0, t1, s0, s1 = z_l[j], z_l[j + 1], th_l[j], th_l[j + 1], dth_l[j], dth_l[j + 1]
        hz = z1 - z0
        t = min(max((travel - z0) / hz, 0.0), 1.0)
    t2, t3 = t * t, t * t * t
    return ((2 * t3 - 3 * t2 + 1) * t0 + (t3 - 2 * t2 + t) * hz * s0 + (-2 * t3 + 3 * t2) * t1
            + (t3 - t2) * hz * s1)
