"""The hardpoint corner solved exactly at (travel, rack), vectorised, with branch tracking.

Model (ISO 8855, mm; see CONVENTIONS.md): the lower arm turns about its pivot axis
``lca_front``-``lca_rear`` by the angle ``theta``, the upper arm about
``uca_front``-``uca_rear`` by ``phi``; the upright is rigid (``lca_outer``,
``uca_outer``, ``tie_outer``, ``wheel_center``, ``spindle_point`` and an upright-mounted
``damper_outer`` keep their relative positions); the tie rod keeps its length between
``tie_inner`` (moved along y by the rack) and ``tie_outer``.

For a given lower-arm angle the pose is closed form:

1. ``L = lca_outer`` moves on a circle about the lower arm's axis;
2. ``U = uca_outer`` lies on the upper arm's circle and on the sphere ``|U - L| =
   |uca_outer - lca_outer|``: a circle/sphere intersection (two roots);
3. the upright may still turn about the axis L-U; ``tie_outer`` moves on a circle about
   that axis and must lie on the sphere of the tie rod's length about ``tie_inner``: a
   second circle/sphere intersection (two roots) fixes the upright.

The two roots of each intersection are ``centre +/- half-angle``; the design fixes which
sign is its assembly, and keeping the sign is exact branch tracking (the roots only meet
at a toggle).  To hit a travel target (the wheel centre's z displacement, + = bump) a
safeguarded Newton iteration on ``theta`` (analytic derivative, bisection fallback inside
a bracket, which also finds where the linkage stops closing) solves it to
:data:`TRAVEL_TOL_MM`, then one more Newton step polishes it (residuals ~1e-13 mm).  It
starts from a cubic Hermite inverse of a rack-0 table of the design's branch and accepts a
root only on the part of the branch connected to the design angle (the linkage closes and
the travel rises at :data:`FOLD_CHECK_FRACTIONS` of the way to it); where the travel turns
back or a loop opens first, the point is out of reach and the message says where the reach
ends.  Every point is solved on its own, so a sweep does not depend on its order.  Velocities are analytic: for a unit rate of ``theta`` the
lower joint moves as the arm's rotation gives, the upper arm's rate follows from the
rigid L-U distance, the upright's angular velocity from the rigidity of L-U and the tie
rod's length.  Dividing by the wheel centre's vertical velocity gives every derivative
per mm of travel (at fixed rack), which :mod:`dws_nb.metrics` uses.

The kernels are written once over the ``ops`` namespaces of :mod:`dws_nb._ops`: Python
floats for one pose, numpy arrays (in cache-sized blocks) for many.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from functools import cached_property
import math
import weakref
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _ops as V
from .geometry import as_finite
from ._status import STATUS_INFEASIBLE, STATUS_NAMES, STATUS_OK, STATUS_SINGULAR, StatusMixin
from .design import Design, POINT_NAMES, DAMPER_POINT_NAMES

Array = NDArray[np.float64]

__all__ = [
    "CornerPose",
    "solve",
    "solve_lca_angle",
    "STATUS_NAMES",
    "TRAVEL_TOL_MM",
    "TOGGLE_TOL_MM",
]

#: The travel target is met to this (mm): |W_z - W_z,design - travel_mm| <= it.
TRAVEL_TOL_MM = 1e-9
#: A loop closes when its gap is at most this (mm).
CLOSE_TOL_MM = 1e-9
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


# why a point failed (infeasible) or is singular
_NONE, _UPPER, _TIE, _EXTREMUM = 0, 1, 2, 3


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
    """The prepared model of ``design`` (cached per design object)."""
    if not isinstance(design, Design):
        raise ValueError(f"design must be a dws_nb Design, got {type(design).__name__}")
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


# --------------------------------------------------------------------------------------
# The closed-form kernel
# --------------------------------------------------------------------------------------


def _circle_sphere(o, c: V.Vec, k: V.Vec, r, s: V.Vec, R, sign):
    """Where the circle (centre ``c``, unit axis ``k``, radius ``r``) meets the sphere
    ``|x - s| = R``, on the root ``sign``: the unit radial direction ``u`` of the point,
    its gap (mm, 0 when it closes) and its margin to a toggle (mm)."""
    d = V.sub(c, s)
    p = V.axpy(-V.dot(d, k), k, d)  # d projected on the circle's plane
    pn = V.norm(o, p)
    base = V.dot(d, d) + r * r
    rho = 2.0 * r * pn
    dmin = o.sqrt(o.maximum(base - rho, 0.0))
    dmax = o.sqrt(base + rho)
    gap = o.maximum(o.maximum(dmin - R, R - dmax), 0.0)
    margin = o.minimum(R - dmin, dmax - R)
    cos_ = o.div(R * R - base, rho, 1.0)
    cos_ = o.minimum(o.maximum(cos_, -1.0), 1.0)  # a loop that does not close is drawn at nearest approach
    sin_ = sign * o.sqrt(1.0 - cos_ * cos_)
    ph = V.scale(o.div(1.0, pn, 0.0), p)
    u = V.comb(cos_, ph, sin_, V.cross(k, ph))
    return u, gap, margin


def _kinematics(o, m: _Model, theta, rack, full: bool = False) -> dict:
    """The pose at lower-arm angle ``theta`` (rad, 0 = design, + = bump) and ``rack`` (mm),
    with velocities per unit rate of ``theta``; ``full`` adds the other points and the
    rates per mm of travel."""
    ct, st = o.cos(theta), o.sin(theta)
    u_l = V.comb(ct, m.e1_l, st, m.e2_l)
    L = V.axpy(m.r_l, u_l, m.c_l)
    vL = V.scale(m.r_l, V.comb(-st, m.e1_l, ct, m.e2_l))
    u, gap_u, margin_u = _circle_sphere(o, m.c_u, m.k_u, m.r_u, L, m.l_ul, m.s_u)
    U = V.axpy(m.r_u, u, m.c_u)
    dUL = V.sub(U, L)
    l_ul = V.norm(o, dUL)
    e = V.scale(o.div(1.0, l_ul, 0.0), dUL)
    I = (m.tie_inner[0], m.tie_inner[1] + rack, m.tie_inner[2])
    c_t = V.axpy(m.t_ax, e, L)
    g, gap_t, margin_t = _circle_sphere(o, c_t, e, m.rho_t, I, m.l_t, m.s_t)
    h = V.cross(e, g)
    T = V.axpy(m.rho_t, g, c_t)
    # velocities per unit d theta
    tU = V.scale(m.r_u, V.cross(m.k_u, u))  # dU / d phi
    phid = o.div(V.dot(vL, dUL), V.dot(tU, dUL), math.nan)
    vU = V.scale(phid, tU)
    w_perp = V.scale(o.div(1.0, l_ul * l_ul, 0.0), V.cross(dUL, V.sub(vU, vL)))
    TL = V.sub(T, L)
    TI = V.sub(T, I)
    lam = -o.div(V.dot(V.add(vL, V.cross(w_perp, TL)), TI), m.rho_t * V.dot(h, TI), math.nan)
    w = V.axpy(lam, e, w_perp)
    wl = m.local["W"]
    WL = V.comb(wl[0], e, wl[1], g)
    WL = V.axpy(wl[2], h, WL)
    W = V.add(L, WL)
    vWz = vL[2] + w[0] * WL[1] - w[1] * WL[0]
    feasible = o.and_(gap_u <= CLOSE_TOL_MM, gap_t <= CLOSE_TOL_MM)
    out = {"L": L, "U": U, "T": T, "W": W, "I": I, "vWz": vWz, "feasible": feasible, "gap_u": gap_u,
           "gap_t": gap_t, "margin_u": margin_u, "margin_t": margin_t}
    if not full:
        return out
    sl = m.local["S"]
    S = V.add(L, V.axpy(sl[2], h, V.comb(sl[0], e, sl[1], g)))
    al = m.local["a"]
    a = V.axpy(al[2], h, V.comb(al[0], e, al[1], g))
    # the contact patch: C = W + r d, d = unit(-z + a_z a) in the wheel plane, pointing down
    dn = V.unit(o, (a[2] * a[0], a[2] * a[1], a[2] * a[2] - 1.0))
    C = V.axpy(m.radius, dn, W)
    per_mm = o.div(1.0, vWz, math.nan)
    out.update(S=S, a=a, C=C, u=u, u_l=u_l, w=V.scale(per_mm, w), vL=V.scale(per_mm, vL),
               theta_rate=per_mm, phi_rate=phid * per_mm)
    # the upper arm's angle from the design: u = cos(phi) e1_u + sin(phi) e2_u
    out["phi"] = o.atan2(V.dot(u, m.e2_u), V.dot(u, m.e1_u))
    if m.damper is not None:
        body, q = m.damper
        if body == "upright":
            D = V.add(L, V.axpy(q[2], h, V.comb(q[0], e, q[1], g)))
            vD = V.add(out["vL"], V.cross(out["w"], V.sub(D, L)))
        else:
            c, k, uu, rate = (m.c_l, m.k_l, u_l, per_mm) if body == "lca" else (m.c_u, m.k_u, u, out["phi_rate"])
            Dc = V.axpy(q[2], V.cross(k, uu), V.comb(q[0], k, q[1], uu))
            D = V.add(c, Dc)
            vD = V.scale(rate, V.cross(k, Dc))
        out.update(D=D, vD=vD)
    return out


# --------------------------------------------------------------------------------------
# The travel root
# --------------------------------------------------------------------------------------


def _search_scalar(m: _Model, travel: float, rack: float, x: float, a: float, b: float) -> dict:
    """Safeguarded Newton on theta for one (travel, rack), from ``x`` inside the bracket
    ``(a, b)``: the state the result and its message need."""
    o = V.SCALAR
    xf = ff = math.nan
    fail, gap0 = _NONE, math.nan
    for step in range(MAX_STEPS):
        k = _kinematics(o, m, x, rack)
        f = k["W"][2] - m.W0[2] - travel
        mono = k["feasible"] and k["vWz"] > MIN_TRAVEL_RATE_MM_PER_RAD
        if k["feasible"] and abs(f) <= TRAVEL_TOL_MM:
            polish = x - f / k["vWz"] if mono else x
            return {"theta": polish, "theta_met": x, "converged": True, "rising": mono, "fail": _NONE,
                    "reach": math.nan, "gap": math.nan, "limit_theta": math.nan}
        if step == 0:
            gap0 = k["gap_u"] if k["gap_u"] > CLOSE_TOL_MM else k["gap_t"]
        if mono:
            xf, ff = x, f
            if f < 0.0:
                a = x
            else:
                b = x
            newton = x - f / k["vWz"]
        else:  # beyond the end of the design's run: shrink towards the last good angle
            fail = (_UPPER if k["gap_u"] > CLOSE_TOL_MM else _TIE) if not k["feasible"] else _EXTREMUM
            ref = xf if xf == xf else 0.0
            if x > ref:
                b = x
            else:
                a = x
            newton = math.nan
        x = newton if a < newton < b else 0.5 * (a + b)
        if b - a <= BRACKET_TOL_RAD:
            break
    return {"theta": math.nan, "theta_met": math.nan, "converged": False, "rising": False, "fail": fail,
            "reach": ff + travel, "gap": gap0, "limit_theta": xf}


def _root_scalar(m: _Model, travel: float, rack: float) -> dict:
    """The travel root on the run of the design's branch connected to the design angle."""
    a, b = m.table[3]
    x = _guess(V.SCALAR, m, travel)
    for _ in range(MAX_FOLD_CHECKS):
        r = _search_scalar(m, travel, rack, x, a, b)
        # the root found, or the limit of reach, must be connected to the design angle
        end = r["theta_met"] if r["converged"] else r["limit_theta"]
        if end != end:
            return r
        bound = _fold(V.SCALAR, m, end, rack, r["rising"] or not r["converged"])
        if bound != bound:
            return r
        # it lies beyond a fold or a gap (the travel turns back or a loop opens between the
        # design angle and it): search again short of it
        a, b = (a, bound) if bound > 0.0 else (bound, b)
        x = 0.5 * bound
    return r


def _fold(o, m: _Model, theta, rack, rising):
    """The innermost of FOLD_CHECK_FRACTIONS * theta where the linkage does not close or the
    travel does not rise with theta (NaN where there is none, and theta itself is rising).

    At rack 0 inside the tabulated run of the design's branch there is nothing to check:
    the table is that run (NaN at once)."""
    bound = o.where(rising, math.nan, theta)  # a root where the travel falls is beyond a fold itself
    th = m.table[0]
    known = o.and_(rack == 0.0, theta >= th[0], theta <= th[-1], rising)
    if not o.is_array and known:
        return math.nan
    if o.is_array and known.all():
        return bound
    for frac in FOLD_CHECK_FRACTIONS[::-1]:
        t = theta * frac
        k = _kinematics(o, m, t, rack)
        bad = o.and_(o.not_(o.and_(k["feasible"], k["vWz"] > MIN_TRAVEL_RATE_MM_PER_RAD)), o.not_(known))
        bound = o.where(bad, t, bound)
    return bound


def _search_array(m: _Model, travel: Array, rack: Array, x: Array, a: Array, b: Array) -> dict:
    """The same iteration on 1-D arrays, iterating only on the unconverged elements."""
    o = V.ARRAY
    n = travel.size
    x, a, b = x.copy(), a.copy(), b.copy()
    xf = np.full(n, np.nan)
    ff = np.full(n, np.nan)
    fail = np.zeros(n, np.int8)
    gap0 = np.full(n, np.nan)
    done = np.zeros(n, bool)
    rising = np.zeros(n, bool)
    polish = np.full(n, np.nan)
    idx = np.arange(n)
    for step in range(MAX_STEPS):
        xa, ra, ta = x[idx], rack[idx], travel[idx]
        k = _kinematics(o, m, xa, ra)
        f = k["W"][2] - m.W0[2] - ta
        feas = k["feasible"]
        good = feas & (np.abs(f) <= TRAVEL_TOL_MM)
        done[idx[good]] = True
        if step == 0:
            gap0 = np.where(k["gap_u"] > CLOSE_TOL_MM, k["gap_u"], k["gap_t"])
        vWz = k["vWz"]
        mono = feas & (vWz > MIN_TRAVEL_RATE_MM_PER_RAD)
        rising[idx[good]] = mono[good]
        xf[idx[mono]] = xa[mono]
        ff[idx[mono]] = f[mono]
        bad = ~mono
        fail[idx[bad]] = np.where(feas[bad], _EXTREMUM, np.where(k["gap_u"][bad] > CLOSE_TOL_MM, _UPPER, _TIE))
        ref = xf[idx]
        ref = np.where(np.isfinite(ref), ref, 0.0)
        aa = np.where((mono & (f < 0.0)) | (bad & (xa <= ref)), xa, a[idx])
        bb = np.where((mono & (f >= 0.0)) | (bad & (xa > ref)), xa, b[idx])
        newton = xa - f / np.where(mono, vWz, 1.0)
        polish[idx[good]] = np.where(mono[good], newton[good], xa[good])
        use = mono & (newton > aa) & (newton < bb)
        a[idx] = aa
        b[idx] = bb
        x[idx] = np.where(good, xa, np.where(use, newton, 0.5 * (aa + bb)))
        keep = ~good & (bb - aa > BRACKET_TOL_RAD)
        idx = idx[keep]
        if idx.size == 0:
            break
    return {"theta": np.where(done, polish, np.nan), "theta_met": np.where(done, x, np.nan), "converged": done,
            "rising": rising, "fail": np.where(done, _NONE, fail),
            "reach": np.where(done, np.nan, ff + travel), "gap": np.where(done, np.nan, gap0),
            "limit_theta": np.where(done, np.nan, xf)}


def _root_array(m: _Model, travel: Array, rack: Array) -> dict:
    """:func:`_root_scalar` on 1-D arrays."""
    lo, hi = m.table[3]
    a, b = np.full(travel.size, lo), np.full(travel.size, hi)
    r = _search_array(m, travel, rack, _guess(V.ARRAY, m, travel), a, b)
    todo = np.flatnonzero(r["converged"] | np.isfinite(r["limit_theta"]))
    for _ in range(MAX_FOLD_CHECKS):
        if not todo.size:
            break
        conv = r["converged"][todo]
        end = np.where(conv, r["theta_met"][todo], r["limit_theta"][todo])
        bound = _fold(V.ARRAY, m, end, rack[todo], r["rising"][todo] | ~conv)
        again = np.isfinite(bound)
        todo, bound = todo[again], bound[again]
        if not todo.size:
            break
        a[todo] = np.where(bound > 0.0, a[todo], bound)
        b[todo] = np.where(bound > 0.0, bound, b[todo])
        sub = _search_array(m, travel[todo], rack[todo], 0.5 * bound, a[todo], b[todo])
        for key, v in sub.items():
            r[key][todo] = v
        todo = todo[sub["converged"] | np.isfinite(sub["limit_theta"])]
    return r


# --------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------

#: The solved points: hardpoint names (mm), chassis frame.
POSE_POINTS = POINT_NAMES + DAMPER_POINT_NAMES


@dataclass(frozen=True, eq=False)
class CornerPose(StatusMixin):
    """What :func:`solve` returns, for scalar inputs or arrays of one broadcast shape ``S``.

    Attributes
    ----------
    design : the :class:`~dws_nb.design.Design`.
    travel_mm, rack_mm : float or array ``S``: the inputs (for :func:`solve_lca_angle`,
        the travel the angle gives).
    status_code : 0 ok, 1 infeasible, 2 singular (``status`` gives the names).
    lca_angle_rad, uca_angle_rad : the arms' rotations from the design (NaN where
        infeasible); + lca_angle = towards bump.
    points : name -> ``S + (3,)`` (mm), every hardpoint in the pose (NaN where infeasible).
    spin_axis : ``S + (3,)`` unit, outboard.  contact_patch : ``S + (3,)`` (mm).
    residual_mm : float or array ``S``: the largest violation of any link length, rigid
        upright distance or the travel target (mm).
    """

    design: Design
    travel_mm: object
    rack_mm: object
    status_code: object
    _k: dict = field(repr=False)
    _info: dict = field(repr=False)

    @property
    def lca_angle_rad(self):
        return self._info["theta"]

    @property
    def uca_angle_rad(self):
        return self._k["phi"]

    @cached_property
    def points(self) -> dict[str, Array]:
        k, d = self._k, self.design
        comp = {"uca_outer": k["U"], "lca_outer": k["L"], "tie_inner": k["I"], "tie_outer": k["T"],
                "wheel_center": k["W"], "spindle_point": k["S"]}
        if d.has_damper:
            comp["damper_outer"] = k["D"]
        nan = ~np.asarray(self.ok)
        out = {}
        for name in POSE_POINTS:
            if name in comp:
                out[name] = _as_points(comp[name], self.shape)
            elif getattr(d, name, None) is not None:
                out[name] = np.broadcast_to(getattr(d, name), self.shape + (3,)).copy()
            else:
                continue
            if nan.any():
                out[name][nan] = np.nan
        return out

    @cached_property
    def spin_axis(self) -> Array:
        return _as_points(self._k["a"], self.shape)

    @cached_property
    def contact_patch(self) -> Array:
        return _as_points(self._k["C"], self.shape)

    @cached_property
    def residual_mm(self):
        """Max |violation| (mm) of every constraint the pose must keep; NaN where infeasible."""
        d, p = self.design, self.points
        dist = lambda x, y: np.linalg.norm(x - y, axis=-1)  # noqa: E731
        checks = [
            dist(p["lca_outer"], d.lca_front) - np.linalg.norm(d.lca_outer - d.lca_front),
            dist(p["lca_outer"], d.lca_rear) - np.linalg.norm(d.lca_outer - d.lca_rear),
            dist(p["uca_outer"], d.uca_front) - np.linalg.norm(d.uca_outer - d.uca_front),
            dist(p["uca_outer"], d.uca_rear) - np.linalg.norm(d.uca_outer - d.uca_rear),
            dist(p["tie_outer"], p["tie_inner"]) - np.linalg.norm(d.tie_outer - d.tie_inner),
            p["wheel_center"][..., 2] - d.wheel_center[2] - np.asarray(self.travel_mm),
            p["tie_inner"][..., 1] - d.tie_inner[1] - np.asarray(self.rack_mm),
        ]
        rigid = ["lca_outer", "uca_outer", "tie_outer", "wheel_center", "spindle_point"]
        if d.damper_outer_on == "upright":
            rigid.append("damper_outer")
        for i, a in enumerate(rigid):
            for b_ in rigid[i + 1:]:
                checks.append(dist(p[a], p[b_]) - np.linalg.norm(getattr(d, a) - getattr(d, b_)))
        if d.damper_outer_on in ("lca", "uca"):
            arm = d.damper_outer_on
            for piv in ("front", "rear", "outer"):
                ref = getattr(d, f"{arm}_{piv}")
                checks.append(dist(p["damper_outer"], p[f"{arm}_{piv}"]) - np.linalg.norm(d.damper_outer - ref))
        r = np.max(np.abs(np.array(checks)), axis=0)
        return float(r) if np.ndim(r) == 0 else r

    @property
    def message(self):
        """Why each point is what it is: a str, or a list of str (row-major)."""
        if self.shape == ():
            return _message(self, ())
        return [_message(self, i) for i in np.ndindex(self.shape)]


def _as_points(v: V.Vec, shape: tuple) -> Array:
    return np.stack([np.broadcast_to(np.asarray(c, dtype=np.float64), shape) for c in v], axis=-1)


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _loop_phrase(m: _Model, which: int) -> str:
    if which == _UPPER:
        return (f"the upper loop (the upright, {m.l_ul:.1f} mm between its ball joints, to the upper arm) "
                "cannot close")
    return f"the tie-rod loop (the tie rod, {m.l_t:.1f} mm long, to the steering arm) cannot close"


def _message(r: CornerPose, i: tuple) -> str:
    m = model(r.design)
    info = {k: np.asarray(v)[i] for k, v in r._info.items()}
    travel, rack = float(np.asarray(r.travel_mm)[i]), float(np.asarray(r.rack_mm)[i])
    code = int(np.asarray(r.status_code)[i])
    if "angle_in" in r._info:  # solve_lca_angle: the input is the lower arm's angle
        where = f"lower-arm angle {_fmt(float(info['angle_in']))} rad, rack {_fmt(rack)} mm"
    else:
        where = f"travel {_fmt(travel)} mm, rack {_fmt(rack)} mm"
    if code == STATUS_OK:
        return f"Assembles at {where}."
    if code == STATUS_SINGULAR:
        which = int(info["singular"])
        if which == _UPPER:
            why = ("the upper loop is at a toggle: the upper arm's outer joint moves perpendicular to the upright, "
                   "where the two assemblies merge")
        elif which == _TIE:
            why = ("the tie-rod loop is at a toggle: the tie rod is perpendicular to the path of tie_outer about "
                   "the steering axis, where the two assemblies merge")
        else:
            why = "the wheel centre's travel is at an extremum (it does not move vertically)"
        return f"Singular at {where}: {why}; rates per mm of travel are undefined."
    fail, reach, gap = int(info["fail"]), float(info["reach"]), float(info["gap"])
    if math.isfinite(reach):
        beyond = f"the target is {abs(travel - reach):.3g} mm beyond"
        if fail == _EXTREMUM:
            k = _kinematics(V.SCALAR, m, float(info["limit_theta"]), rack)
            loop, margin = ("upper loop", k["margin_u"]) if k["margin_u"] < k["margin_t"] else \
                ("tie-rod loop", k["margin_t"])
            limit = (f"Infeasible at {where}: out of reach; at this rack the wheel centre's travel is limited to "
                     f"{reach:.3f} mm")
            if margin <= TOGGLE_TOL_MM:  # the bracket closed on the toggle itself
                return f"{limit}, where the {loop} reaches a toggle (its two assemblies merge); {beyond}."
            return (f"{limit}, where it turns back (the nearer toggle there: the {loop}, {margin:.3g} mm from it); "
                    f"{beyond}.")
        return f"Infeasible at {where}: out of reach; beyond travel {reach:.3f} mm {_loop_phrase(m, fail)}; {beyond}."
    return f"Infeasible at {where}: {_loop_phrase(m, fail)}; it misses by {gap:.3g} mm."


def _inputs(travel_mm, rack_mm, names=("travel_mm", "rack_mm")):
    vals = [as_finite(v, name) for v, name in zip((travel_mm, rack_mm), names)]
    try:
        shape = np.broadcast_shapes(vals[0].shape, vals[1].shape)
    except ValueError:
        raise ValueError(f"{names[0]} {vals[0].shape} and {names[1]} {vals[1].shape} do not broadcast") from None
    return vals[0], vals[1], shape


def solve(design: Design, travel_mm: ArrayLike = 0.0, rack_mm: ArrayLike = 0.0) -> CornerPose:
    """Solve the corner exactly at wheel travel ``travel_mm`` and rack ``rack_mm``.

    Parameters
    ----------
    design : Design
    travel_mm : float or array
        Wheel-centre vertical displacement from the design (mm, + = bump).
    rack_mm : float or array
        ``tie_inner`` displacement along y from the design (mm, + = towards +y, left).
        Both broadcast together to the result's shape ``S``.

    Returns
    -------
    CornerPose
        Per element: status (``ok``, ``infeasible`` with the loop that cannot close and
        by how much, or ``singular`` at a toggle), the pose and the analytic rates that
        :func:`dws_nb.metrics.compute` turns into the outputs of CONVENTIONS.md.  The
        branch is the design's assembly everywhere (no dependence on the order of the
        inputs).

    Raises
    ------
    ValueError
        ``design`` is not a Design, or the inputs are not finite numbers or do not broadcast.
    """
    m = model(design)
    t, r, shape = _inputs(travel_mm, rack_mm)
    if shape == ():
        info = _root_scalar(m, float(t), float(r))
        return _finish_scalar(m, info, float(t), float(r))
    tf = np.ascontiguousarray(np.broadcast_to(t, shape), dtype=np.float64).reshape(-1)
    rf = np.ascontiguousarray(np.broadcast_to(r, shape), dtype=np.float64).reshape(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        parts = [_finish_array(m, _root_array(m, tf[s], rf[s]), tf[s], rf[s]) for s in _blocks(tf.size)]
    return _join(m, parts, tf, rf, shape)


def solve_lca_angle(design: Design, lca_angle_rad: ArrayLike, rack_mm: ArrayLike = 0.0) -> CornerPose:
    """The pose at a given lower-arm angle (rad from the design, + = towards bump), closed
    form, no travel root; ``travel_mm`` of the result is the travel it gives."""
    m = model(design)
    th, r, shape = _inputs(lca_angle_rad, rack_mm, ("lca_angle_rad", "rack_mm"))
    if shape == ():
        k = _kinematics(V.SCALAR, m, float(th), float(r))
        info = {"theta": float(th), "theta_met": float(th), "angle_in": float(th), "limit_theta": math.nan,
                "converged": bool(k["feasible"]), "fail": _NONE if k["feasible"] else
                (_UPPER if k["gap_u"] > CLOSE_TOL_MM else _TIE), "reach": math.nan,
                "gap": k["gap_u"] if k["gap_u"] > CLOSE_TOL_MM else k["gap_t"]}
        travel = k["W"][2] - m.W0[2] if k["feasible"] else math.nan
        return _finish_scalar(m, info, travel, float(r))
    tf = np.ascontiguousarray(np.broadcast_to(th, shape), dtype=np.float64).reshape(-1)
    rf = np.ascontiguousarray(np.broadcast_to(r, shape), dtype=np.float64).reshape(-1)
    parts, travels = [], []
    with np.errstate(divide="ignore", invalid="ignore"):
        for s in _blocks(tf.size):
            k = _kinematics(V.ARRAY, m, tf[s], rf[s])
            feas = k["feasible"]
            info = {"theta": np.where(feas, tf[s], np.nan), "theta_met": np.where(feas, tf[s], np.nan),
                    "angle_in": tf[s], "limit_theta": np.full(feas.shape, np.nan), "converged": feas,
                    "fail": np.where(feas, _NONE, np.where(k["gap_u"] > CLOSE_TOL_MM, _UPPER, _TIE)).astype(np.int8),
                    "reach": np.full(feas.shape, np.nan),
                    "gap": np.where(k["gap_u"] > CLOSE_TOL_MM, k["gap_u"], k["gap_t"])}
            travel = np.where(feas, k["W"][2] - m.W0[2], np.nan)
            travels.append(travel)
            parts.append(_finish_array(m, info, travel, rf[s]))
    return _join(m, parts, np.concatenate(travels), rf, shape)


def _blocks(n: int):
    return [slice(lo, min(lo + CHUNK, n)) for lo in range(0, n, CHUNK)] or [slice(0, 0)]


def _status(o, k: dict, converged):
    """Status and singular kind from a final evaluation."""
    toggle_u = k["margin_u"] <= TOGGLE_TOL_MM
    toggle_t = k["margin_t"] <= TOGGLE_TOL_MM
    flat = abs(k["vWz"]) <= MIN_TRAVEL_RATE_MM_PER_RAD
    kind = o.where(toggle_u, _UPPER, o.where(toggle_t, _TIE, o.where(flat, _EXTREMUM, _NONE)))
    singular = o.or_(toggle_u, toggle_t, flat)
    code = o.where(converged, o.where(singular, STATUS_SINGULAR, STATUS_OK), STATUS_INFEASIBLE)
    return code, o.where(converged, kind, _NONE)


_NAN3 = (math.nan, math.nan, math.nan)


def _finish_scalar(m: _Model, info: dict, travel: float, rack: float) -> CornerPose:
    o = V.SCALAR
    if info["converged"]:
        k = _kinematics(o, m, info["theta"], rack, full=True)
        if not k["feasible"]:  # the final Newton polish stepped past a toggle: keep the met angle
            info = dict(info, theta=info["theta_met"])
            k = _kinematics(o, m, info["theta"], rack, full=True)
        code, kind = _status(o, k, True)
    else:
        k = {n: _NAN3 for n in ("L", "U", "T", "W", "S", "a", "C", "u", "u_l", "w", "vL", "D", "vD")}
        k.update(vWz=math.nan, theta_rate=math.nan, phi_rate=math.nan, phi=math.nan, margin_u=math.nan,
                 margin_t=math.nan)
        k["I"] = (m.tie_inner[0], m.tie_inner[1] + rack, m.tie_inner[2])
        code, kind = STATUS_INFEASIBLE, _NONE
    if code == STATUS_SINGULAR:
        k = _undefined_rates(k)
    info = dict(info, singular=kind)
    return CornerPose(design=m.design, travel_mm=travel, rack_mm=rack, status_code=code, _k=k, _info=info)


_RATE_KEYS = ("w", "vL", "vD")


def _undefined_rates(k: dict) -> dict:
    """At a toggle the rates per mm of travel are undefined: NaN, never a huge number."""
    k = dict(k)
    for n in _RATE_KEYS:
        if n in k:
            k[n] = tuple(c * math.nan for c in k[n])
    k["theta_rate"] = k["theta_rate"] * math.nan
    k["phi_rate"] = k["phi_rate"] * math.nan
    return k


def _finish_array(m: _Model, info: dict, travel: Array, rack: Array) -> tuple[dict, dict, Array]:
    o = V.ARRAY
    k = _kinematics(o, m, info["theta"], rack, full=True)
    back = info["converged"] & ~k["feasible"]
    if back.any():  # the final Newton polish stepped past a toggle: keep the met angle there
        info = dict(info, theta=np.where(back, info["theta_met"], info["theta"]))
        k = _kinematics(o, m, info["theta"], rack, full=True)
    code, kind = _status(o, k, info["converged"])
    code = np.asarray(code, dtype=np.int8)
    sing = code == STATUS_SINGULAR
    if sing.any():
        for n in _RATE_KEYS:
            if n in k:
                k[n] = tuple(np.where(sing, np.nan, c) for c in k[n])
        k["theta_rate"] = np.where(sing, np.nan, k["theta_rate"])
        k["phi_rate"] = np.where(sing, np.nan, k["phi_rate"])
    info = dict(info, singular=np.asarray(kind, dtype=np.int8))
    return k, info, code


def _join(m: _Model, parts: list, travel: Array, rack: Array, shape: tuple) -> CornerPose:
    def cat(values):
        if isinstance(values[0], tuple):
            return tuple(cat([v[j] for v in values]) for j in range(3))
        arrs = [np.broadcast_to(np.asarray(v), np.shape(p[2])) for v, p in zip(values, parts)]
        return np.concatenate(arrs).reshape(shape)

    keys = [n for n, v in parts[0][0].items() if n not in ("feasible",)]
    k = {n: cat([p[0][n] for p in parts]) for n in keys}
    info = {n: cat([p[1][n] for p in parts]) for n in parts[0][1]}
    code = np.concatenate([p[2] for p in parts]).reshape(shape)
    return CornerPose(design=m.design, travel_mm=travel.reshape(shape), rack_mm=rack.reshape(shape),
                      status_code=code, _k=k, _info=info)
