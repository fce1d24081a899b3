"""The corner's closed-form pose at a lower-arm angle and rack, with its velocities.

For a given lower-arm angle the pose is closed form: two circle/sphere intersections
(the upper loop, then the tie-rod loop), each on the design's root.  See
:mod:`dws_nb.corner.solve` for the method."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .. import _ops as V

if TYPE_CHECKING:
    from .model import _Model

#: A loop closes when its gap is at most this (mm).
CLOSE_TOL_MM = 1e-9

# why a point failed (infeasible) or is singular, and what ends the reach at a rack:
# a loop's toggle, an extremum of the travel, or the half turn of the lower arm (the search limit)
_NONE, _UPPER, _TIE, _EXTREMUM, _HALF_TURN = 0, 1, 2, 3, 4


# --------------------------------------------------------------------------------------
# The closed-form kernel
# --------------------------------------------------------------------------------------


def _span(o, c: V.Vec, k: V.Vec, r, s: V.Vec):
    """The circle (centre ``c``, unit axis ``k``, radius ``r``) seen from ``s``: ``c - s``
    projected on the circle's plane ``p``, its length ``pn``, ``|c - s|^2 + r^2`` and
    ``2 r pn``, and the distances from ``s`` to the circle's nearest and farthest points."""
    d = V.sub(c, s)
    p = V.axpy(-V.dot(d, k), k, d)  # d projected on the circle's plane
    pn = V.norm(o, p)
    base = V.dot(d, d) + r * r
    rho = 2.0 * r * pn
    dmin = o.sqrt(o.maximum(base - rho, 0.0))
    dmax = o.sqrt(base + rho)
    return p, pn, base, rho, dmin, dmax


def _margin(o, c: V.Vec, k: V.Vec, r, s: V.Vec, R):
    """The margin to a toggle (mm) of where the circle meets the sphere ``|x - s| = R`` (as
    :func:`_circle_sphere` gives it, without the point)."""
    dmin, dmax = _span(o, c, k, r, s)[4:]
    return o.minimum(R - dmin, dmax - R)


def _circle_sphere(o, c: V.Vec, k: V.Vec, r, s: V.Vec, R, sign):
    """Where the circle (centre ``c``, unit axis ``k``, radius ``r``) meets the sphere
    ``|x - s| = R``, on the root ``sign``: the unit radial direction ``u`` of the point,
    its gap (mm, 0 when it closes) and its margin to a toggle (mm)."""
    p, pn, base, rho, dmin, dmax = _span(o, c, k, r, s)
    gap = o.maximum(o.maximum(dmin - R, R - dmax), 0.0)
    margin = o.minimum(R - dmin, dmax - R)
    cos_ = o.div(R * R - base, rho, 1.0)
    cos_ = o.minimum(o.maximum(cos_, -1.0), 1.0)  # a loop that does not close is drawn at nearest approach
    sin_ = sign * o.sqrt(1.0 - cos_ * cos_)
    ph = V.scale(o.div(1.0, pn, 0.0), p)
    u = V.comb(cos_, ph, sin_, V.cross(k, ph))
    return u, gap, margin


def _lower(o, m: _Model, theta):
    """The lower arm at angle ``theta`` (rad): cos and sin of it, its unit radial direction
    ``u_l`` and its outer joint ``L``."""
    ct, st = o.cos(theta), o.sin(theta)
    u_l = V.comb(ct, m.e1_l, st, m.e2_l)
    return ct, st, u_l, V.axpy(m.r_l, u_l, m.c_l)


def _upper(o, m: _Model, theta):
    """The upper loop at lower-arm angle ``theta`` (rad): the lower arm's unit radial
    direction ``u_l``, its outer joint ``L`` and velocity ``vL`` per unit rate of theta, and
    the upper loop's ``u``, gap and margin (mm) as :func:`_circle_sphere` gives them.  The
    upper loop does not depend on the rack."""
    ct, st, u_l, L = _lower(o, m, theta)
    vL = V.scale(m.r_l, V.comb(-st, m.e1_l, ct, m.e2_l))
    u, gap_u, margin_u = _circle_sphere(o, m.c_u, m.k_u, m.r_u, L, m.l_ul, m.s_u)
    return u_l, L, vL, u, gap_u, margin_u


def _upper_margin(o, m: _Model, theta):
    """The upper loop's margin to a toggle (mm) at lower-arm angle ``theta`` (the reach's
    search for its interval), without the pose."""
    return _margin(o, m.c_u, m.k_u, m.r_u, _lower(o, m, theta)[3], m.l_ul)


def _axis(o, m: _Model, L, u):
    """The upright's axis L-U from the upper loop's ``u``: U, U - L, its length and unit direction."""
    U = V.axpy(m.r_u, u, m.c_u)
    dUL = V.sub(U, L)
    l_ul = V.norm(o, dUL)
    return U, dUL, l_ul, V.scale(o.div(1.0, l_ul, 0.0), dUL)


def _tie_loop(o, m: _Model, L, e, rack):
    """The tie-rod loop about the upright's axis (``L``, unit ``e``) at ``rack``: the tie
    rod's inner joint I, the centre of tie_outer's circle about the axis, and its unit radial
    direction g, gap and margin (mm) as :func:`_circle_sphere` gives them."""
    I, c_t = _tie_circle(m, L, e, rack)
    g, gap_t, margin_t = _circle_sphere(o, c_t, e, m.rho_t, I, m.l_t, m.s_t)
    return I, c_t, g, gap_t, margin_t


def _tie_circle(m: _Model, L, e, rack):
    """The tie rod's inner joint at ``rack`` and the centre of tie_outer's circle about the
    upright's axis (``L``, unit ``e``)."""
    return (m.tie_inner[0], m.tie_inner[1] + rack * m.rack_gain, m.tie_inner[2]), V.axpy(m.t_ax, e, L)


def _tie_margin(o, m: _Model, theta, rack):
    """The tie-rod loop's margin to a toggle (mm) at lower-arm angle ``theta`` and ``rack``,
    without the velocities (the reach's roots of that margin)."""
    L = _lower(o, m, theta)[3]
    e = _axis(o, m, L, _circle_sphere(o, m.c_u, m.k_u, m.r_u, L, m.l_ul, m.s_u)[0])[3]
    I, c_t = _tie_circle(m, L, e, rack)
    return _margin(o, c_t, e, m.rho_t, I, m.l_t)


def _upper_pose(o, m: _Model, theta) -> dict:
    """The part of the pose at lower-arm angle ``theta`` that does not depend on the rack:
    the upper loop (:func:`_upper`), the upright's axis L-U (``U``, ``dUL``, its length
    ``l_ul`` and unit direction ``e``), the upper arm's rate ``phid`` and the upright's
    angular velocity about axes normal to L-U, ``w_perp``, per unit rate of theta."""
    u_l, L, vL, u, gap_u, margin_u = _upper(o, m, theta)
    U, dUL, l_ul, e = _axis(o, m, L, u)
    # velocities per unit d theta
    tU = V.scale(m.r_u, V.cross(m.k_u, u))  # dU / d phi
    phid = o.div(V.dot(vL, dUL), V.dot(tU, dUL), math.nan)
    vU = V.scale(phid, tU)
    w_perp = V.scale(o.div(1.0, l_ul * l_ul, 0.0), V.cross(dUL, V.sub(vU, vL)))
    return {"u_l": u_l, "L": L, "vL": vL, "u": u, "gap_u": gap_u, "margin_u": margin_u, "U": U, "dUL": dUL,
            "l_ul": l_ul, "e": e, "phid": phid, "w_perp": w_perp}


def _kinematics(o, m: _Model, theta, rack, full: bool = False) -> dict:
    """The pose at lower-arm angle ``theta`` (rad, 0 = design, + = bump) and ``rack`` (mm),
    with velocities per unit rate of ``theta``; ``full`` adds the other points and the
    rates per mm of travel."""
    return _pose(o, m, _upper_pose(o, m, theta), rack, full)


def _pose(o, m: _Model, up: dict, rack, full: bool = False) -> dict:
    """:func:`_kinematics` from the rack-independent part ``up`` (:func:`_upper_pose`); its
    arrays and ``rack`` broadcast together (one upper loop for many racks)."""
    L, vL, u, U, e, phid, w_perp = up["L"], up["vL"], up["u"], up["U"], up["e"], up["phid"], up["w_perp"]
    gap_u = up["gap_u"]
    I, c_t, g, gap_t, margin_t = _tie_loop(o, m, L, e, rack)
    h = V.cross(e, g)
    T = V.axpy(m.rho_t, g, c_t)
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
           "gap_t": gap_t, "margin_u": up["margin_u"], "margin_t": margin_t}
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
    u_l = up["u_l"]
    out.update(S=S, a=a, C=C, u=u, u_l=u_l, dUL=up["dUL"], l_ul=up["l_ul"], w=V.scale(per_mm, w),
               vL=V.scale(per_mm, vL), theta_rate=per_mm, phi_rate=phid * per_mm)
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
