"""The exact enumeration of the paper's assemblies (replacing its NSolve).

1. the lower arm is driven by ``beta``, which fixes the upright's base ``UprightL``;
2. ``UCAout`` moves on a circle about the upper arm's hinge (its local y axis), and
   ``UprightU`` must lie on the sphere of radius ``|xUprightU|`` about ``UprightL``:
   a circle/sphere intersection gives ``beta_cuc`` in closed form (two roots);
3. with the upright's x axis fixed, ``UprightS`` moves on a circle about that axis and
   must lie on the sphere of radius ``|xRodout|`` about the rod's base: a second
   circle/sphere intersection fixes the upright's rotation (two roots);
4. each of the (up to) four poses is turned into the paper's Euler angles, every
   representation (ZYX has two per rotation, plus shifts by 2 pi) is kept, and those
   inside ``cons`` are the solutions NSolve would return.

No iteration is involved, so every in-domain solution is found, and the residual of
the literal equations is at round-off level.  The kernel is written once over an
``ops`` namespace (see :mod:`dws_nb._ops`): Python floats for one parameter set, numpy
arrays for many.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from .. import _ops as V
from .._status import STATUS_INFEASIBLE, STATUS_OK, STATUS_SINGULAR
from .model import (
    CLOSE_TOL, DOMAIN, DOMAIN_TOL, GIMBAL_TOL, LENGTH_TOL, PI, TOGGLE_TOL, TWO_PI, UNKNOWNS,
)

Array = NDArray[np.float64]

# --------------------------------------------------------------------------------------
# The exact solver.  The kernel is written once over an ``ops`` namespace (see _ops):
# Python floats for one parameter set, numpy arrays for many.
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Loop:
    """How one closed loop fares: gap (units, 0 if it closes), margin to a toggle
    (units), whether every angle closes it, whether the link is too short to reach."""

    gap: object
    margin: object
    free: object
    short: object


def _circle_sphere(o, c: V.Vec, e1: V.Vec, e2: V.Vec, r, s: V.Vec, R):
    """Angles where ``c + r (cos t e1 + sin t e2)`` meets the sphere ``|x - s| = |R|``.

    ``e1, e2`` are orthonormal.  Returns the two roots ``(t-, t+)`` (when the loop cannot
    close, both are the angle of nearest approach, which is where the loop is drawn
    broken) and a :class:`_Loop`.
    """
    d = V.sub(c, s)
    A = 2.0 * r * V.dot(d, e1)
    B = 2.0 * r * V.dot(d, e2)
    base = V.dot(d, d) + r * r
    rho = o.hypot(A, B)
    dmin = o.sqrt(o.maximum(base - rho, 0.0))
    dmax = o.sqrt(base + rho)
    Rabs = abs(R)
    loop = _Loop(gap=o.maximum(o.maximum(dmin - Rabs, Rabs - dmax), 0.0),
                 margin=o.minimum(Rabs - dmin, dmax - Rabs),
                 free=dmax - dmin <= TOGGLE_TOL,
                 short=Rabs < dmin)
    half = o.acos_clip(o.div(R * R - base, rho, 1.0))
    mid = o.atan2(B, A)
    return (mid - half, mid + half), loop


def _lock_alpha_gamma(o, sigma, sign):
    """At gimbal lock split ``alpha + sign * gamma = sigma`` into ``(alpha, gamma)``.

    ``gamma`` is 0 when that puts ``alpha`` in ``[-pi/2, pi/2]``; otherwise the smallest
    ``|gamma|`` that does (it may then fall outside ``[-1, 1]``; the domain test says so).
    """
    excess = o.where(sigma > PI / 2, sigma - PI / 2, o.where(sigma < -PI / 2, sigma + PI / 2, 0.0))
    return sigma - excess, sign * excess


def _euler_zyx(o, R00, R10, R20, R01, R11, R21, R22):
    """Both ZYX triples ``(alpha, beta, gamma)`` of ``R = rotZ(g) rotY(b) rotX(a)``.

    Returns ``((a, b, g), (a + pi, pi - b, g + pi), gimbal)``.  At gimbal lock
    (``cos b = 0``) only ``alpha + gamma`` (``b = -pi/2``) or ``alpha - gamma``
    (``b = pi/2``) is fixed; the first triple is one valid split and the second is not
    a different solution (the caller drops it).
    """
    sb = -R20
    cb = o.hypot(R21, R22)
    gimbal = cb < GIMBAL_TOL
    sign = o.where(sb < 0.0, 1.0, -1.0)
    a_lock, g_lock = _lock_alpha_gamma(o, o.atan2(-sign * R01, R11), sign)
    a = o.where(gimbal, a_lock, o.atan2(R21, R22))
    b = o.where(gimbal, -sign * (PI / 2), o.atan2(sb, cb))
    g = o.where(gimbal, g_lock, o.atan2(R10, R00))
    return (a, b, g), (a + PI, PI - b, g + PI), gimbal


def _rod_angles(o, d: V.Vec):
    """Both ``(beta_cr, gamma_cr)`` with ``rot3D(0, b, g) e_x = d`` (``d`` unit), and gimbal.

    With the rod vertical, ``gamma_cr`` is free: 0 is returned and the second pair is
    not a different solution.
    """
    horizontal = o.hypot(d[0], d[1])
    gimbal = horizontal < GIMBAL_TOL
    b = o.atan2(-d[2], horizontal)
    g = o.where(gimbal, 0.0, o.atan2(d[1], d[0]))
    return (b, g), (PI - b, g + PI), gimbal


_LOW = {n: lo - DOMAIN_TOL for n, (lo, _) in DOMAIN.items()}
_HIGH = {n: hi + DOMAIN_TOL for n, (_, hi) in DOMAIN.items()}
_FULL_TURN = {n for n in UNKNOWNS if DOMAIN[n][1] - DOMAIN[n][0] >= TWO_PI}
_INV_TWO_PI = 1.0 / TWO_PI


def _represent(o, angles: tuple, names: tuple, ref: tuple):
    """Shift ``angles`` towards their domains: the values, whether all are inside, and
    their squared distance to ``ref``."""
    vals, cost, inside = [], 0.0, True
    for name, v, r in zip(names, angles, ref):
        low = _LOW[name]
        v = v - TWO_PI * o.floor((v - low) * _INV_TWO_PI)
        if name not in _FULL_TURN:
            inside = o.and_(inside, v <= _HIGH[name])
        vals.append(v)
        cost = cost + (v - r) * (v - r)
    return vals, inside, cost


_NAN6 = (math.nan,) * 6
_PRUNED_LOOP = _Loop(gap=math.inf, margin=-math.inf, free=False, short=False)


def _kernel(o, p: Mapping, ref: tuple, prune: bool = False) -> dict:
    """Enumerate every assembly of the paper's linkage for parameters ``p``.

    Candidates are numbered ``k = ((i * 2 + j) * 2 + m) * 2 + n`` over the upper-loop
    root ``i``, the tie-rod-loop root ``j``, the upright's Euler representation ``m``
    and the rod's ``n``.  Returns the candidates' unknowns (shifted towards the domain),
    whether each closes both loops (and is not a repeat), whether it is inside the
    domain, its squared distance to ``ref``, and the loops' diagnostics.

    ``prune`` (Python floats only) skips the branch of an upper-loop root whose
    ``beta_cuc`` is outside the domain: its eight candidates are left as NaN, neither
    closing nor inside, which is all :func:`solve_paper` needs to choose.
    """
    beta = p["beta"]
    cb, sb = o.cos(beta), o.sin(beta)
    # The upright's base, carried by the lower arm (ACLCA(0, beta, 0, 0, 0, 0)).
    P_L = (p["txlcu"] * cb, p["tylcu"], -p["txlcu"] * sb)

    # Upper loop: UCAout = t + yUCAout e2 + xUCAout (cos b e1 - sin b e3), with e the
    # columns of rotZ(gamma_cuc) rotX(alpha_cuc), must be |xUprightU| from UprightL.
    ca, sa = o.cos(p["alpha_cuc"]), o.sin(p["alpha_cuc"])
    cg, sg = o.cos(p["gamma_cuc"]), o.sin(p["gamma_cuc"])
    e1, e2, e3 = (cg, sg, 0.0), (-sg * ca, cg * ca, sa), (sg * sa, -cg * sa, ca)
    xU, xUU = p["xUCAout"], p["xUprightU"]
    c_U = V.axpy(p["yUCAout"], e2, (p["txcuc"], p["tycuc"], p["tzcuc"]))
    roots_U, loop_U = _circle_sphere(o, c_U, e1, V.scale(-1.0, e3), xU, P_L, xUU)
    sign_u = o.where(xUU < 0.0, -1.0, 1.0)

    xS, yS, zS, xR = p["xUprightS"], p["yUprightS"], p["zUprightS"], p["xRodout"]
    rho_S = o.hypot(yS, zS)
    has_arm = rho_S > LENGTH_TOL
    cos_l, sin_l = o.div(yS, rho_S, 1.0), o.div(zS, rho_S, 0.0)
    t_cr = (p["txcr"], p["tycr"], p["tzcr"])
    sign_r = o.where(xR < 0.0, -1.0, 1.0)

    closes_U = loop_U.gap <= CLOSE_TOL
    distinct_U = loop_U.margin > TOGGLE_TOL
    ref_up, ref_rod = ref[1:4], ref[4:6]
    cands, closes, inside, costs = [], [], [], []
    loops_S, gimbals = [], []
    for i, b in enumerate(roots_U):
        (b_dom,), b_in, cost_b = _represent(o, (b,), UNKNOWNS[:1], ref[:1])
        if prune and not b_in:
            loops_S.append(_PRUNED_LOOP)
            gimbals += [False, False]
            cands += [_NAN6] * 8
            closes += [False] * 8
            inside += [False] * 8
            costs += [math.inf] * 8
            continue
        U = V.add(c_U, V.comb(xU * o.cos(b), e1, -xU * o.sin(b), e3))
        u = V.scale(sign_u, V.unit(o, V.sub(U, P_L)))  # the upright's x axis
        use_y = abs(u[1]) < 0.9  # a helper axis not parallel to u
        pv = V.unit(o, (o.where(use_y, u[2], 0.0), o.where(use_y, 0.0, -u[2]), o.where(use_y, -u[0], u[1])))
        qv = V.cross(u, pv)
        c_S = V.axpy(xS, u, P_L)
        roots_S, loop_S = _circle_sphere(o, c_S, pv, qv, rho_S, t_cr, xR)
        loops_S.append(loop_S)
        pose_U = o.and_(closes_U, distinct_U) if i else closes_U
        for j, phi in enumerate(roots_S):
            cph, sph = o.cos(phi), o.sin(phi)
            g1 = V.comb(cph, pv, sph, qv)  # where the steering arm's direction goes
            g2 = V.comb(cph, qv, -sph, pv)
            col_y = V.comb(cos_l, g1, -sin_l, g2)
            col_z = V.comb(sin_l, g1, cos_l, g2)
            # R_u = rotY(beta)^T R_g, the upright in the lower arm's frame (entries used)
            R00, R10, R20 = u[0] * cb - u[2] * sb, u[1], u[0] * sb + u[2] * cb
            R01, R11, R21 = col_y[0] * cb - col_y[2] * sb, col_y[1], col_y[0] * sb + col_y[2] * cb
            R22 = col_z[0] * sb + col_z[2] * cb
            up1, up2, gimbal_up = _euler_zyx(o, R00, R10, R20, R01, R11, R21, R22)
            S = V.axpy(rho_S, g1, c_S)
            rod1, rod2, gimbal_rod = _rod_angles(o, V.scale(sign_r, V.unit(o, V.sub(S, t_cr))))
            gimbals.append(o.or_(gimbal_up, gimbal_rod))
            pose = o.and_(pose_U, loop_S.gap <= CLOSE_TOL)
            if j:
                pose = o.and_(pose, loop_S.margin > TOGGLE_TOL)
            ups = [_represent(o, up, UNKNOWNS[1:4], ref_up) for up in (up1, up2)]
            rods = [_represent(o, rod, UNKNOWNS[4:6], ref_rod) for rod in (rod1, rod2)]
            for m, (vals_up, in_up, cost_up) in enumerate(ups):
                rep_up = o.and_(pose, o.not_(gimbal_up)) if m else pose
                in_up = o.and_(b_in, in_up)
                cost_up = cost_b + cost_up
                for n, (vals_rod, in_rod, cost_rod) in enumerate(rods):
                    cands.append((b_dom, *vals_up, *vals_rod))
                    closes.append(o.and_(rep_up, o.not_(gimbal_rod)) if n else rep_up)
                    inside.append(o.and_(in_up, in_rod))
                    costs.append(cost_up + cost_rod)
    return {"ops": o, "pruned": prune, "cands": cands, "closes": closes, "inside": inside, "costs": costs,
            "loop_U": loop_U, "loops_S": loops_S, "gimbals": gimbals, "has_arm": has_arm}


def _zyx_matrix(o, a, b, g) -> tuple:
    """Rows of ``rot3D(a, b, g) = rotZ(g) rotY(b) rotX(a)`` in components."""
    ca, sa, cb, sb, cg, sg = o.cos(a), o.sin(a), o.cos(b), o.sin(b), o.cos(g), o.sin(g)
    return ((cg * cb, cg * sb * sa - sg * ca, cg * sb * ca + sg * sa),
            (sg * cb, sg * sb * sa + cg * ca, sg * sb * ca - cg * sa),
            (-sb, cb * sa, cb * ca))


def _apply(R: tuple, v: V.Vec, t: V.Vec = (0.0, 0.0, 0.0)) -> V.Vec:
    """``R v + t`` for ``R`` given as rows of components."""
    (a, b, c), (d, e, f), (g, h, i) = R
    return (a * v[0] + b * v[1] + c * v[2] + t[0], d * v[0] + e * v[1] + f * v[2] + t[1],
            g * v[0] + h * v[1] + i * v[2] + t[2])


def _forward(o, p: Mapping, u: Mapping) -> dict[str, V.Vec]:
    """The paper's global points (section 3.4) from the six unknowns, in components.

    The same chain as :func:`global_points`, written out for speed; a test checks that
    the two agree.
    """
    ca, sa = o.cos(p["alpha_cuc"]), o.sin(p["alpha_cuc"])
    cg, sg = o.cos(p["gamma_cuc"]), o.sin(p["gamma_cuc"])
    cb, sb = o.cos(u["beta_cuc"]), o.sin(u["beta_cuc"])
    # ACUCA's rotation rot3DZXY = rotZ(g) rotX(a) rotY(b), row by row
    R_uca = ((cg * cb - sg * sa * sb, -sg * ca, cg * sb + sg * sa * cb),
             (sg * cb + cg * sa * sb, cg * ca, sg * sb - cg * sa * cb),
             (-ca * sb, sa, ca * cb))
    t_uca = (p["txcuc"], p["tycuc"], p["tzcuc"])
    # ACLCA(0, beta, 0, 0, 0, 0) is rotY(beta)
    cB, sB = o.cos(p["beta"]), o.sin(p["beta"])
    R_lca = ((cB, 0.0, sB), (0.0, 1.0, 0.0), (-sB, 0.0, cB))
    r0, r1, r2 = _zyx_matrix(o, u["alpha_lcu"], u["beta_lcu"], u["gamma_lcu"])
    # ACUpright = ACLCA(0, beta, 0, 0, 0, 0) . ALCUpright(a, b, g, txlcu, tylcu, 0)
    R_cu = (tuple(cB * a + sB * c for a, c in zip(r0, r2)), r1, tuple(cB * c - sB * a for a, c in zip(r0, r2)))
    t_cu = (p["txlcu"] * cB, p["tylcu"], -p["txlcu"] * sB)
    R_rod = _zyx_matrix(o, 0.0, u["beta_cr"], u["gamma_cr"])
    t_cr = (p["txcr"], p["tycr"], p["tzcr"])
    zero = (0.0, 0.0, 0.0)
    return {
        "UCAinF": t_uca,
        "UCAinR": _apply(R_uca, (0.0, p["yUCAinR"], 0.0), t_uca),
        "UCAout": _apply(R_uca, (p["xUCAout"], p["yUCAout"], 0.0), t_uca),
        "LCAinF": zero,
        "LCAinR": _apply(R_lca, (0.0, p["yLCAinR"], 0.0)),
        "LCAout": _apply(R_lca, (p["xLCAout"], p["yLCAout"], 0.0)),
        "UprightL": t_cu,
        "UprightU": _apply(R_cu, (p["xUprightU"], 0.0, 0.0), t_cu),
        "UprightS": _apply(R_cu, (p["xUprightS"], p["yUprightS"], p["zUprightS"]), t_cu),
        "Rodin": t_cr,
        "Rodout": _apply(R_rod, (p["xRodout"], 0.0, 0.0), t_cr),
    }


def _residual(o, pts: Mapping[str, V.Vec]):
    """Max |equation| over equationsU and equationsS (units)."""
    dU = V.sub(pts["UprightU"], pts["UCAout"])
    dS = V.sub(pts["UprightS"], pts["Rodout"])
    out = abs(dU[0])
    for c in (dU[1], dU[2], dS[0], dS[1], dS[2]):
        out = o.maximum(out, abs(c))
    return out



def _points_array(pts: Mapping[str, V.Vec]) -> dict[str, Array]:
    """Points of one pose (Python-float components) as arrays ``(3,)``."""
    return {n: np.array(v) for n, v in pts.items()}


def _candidates(k: dict) -> tuple[Array, NDArray[np.bool_]]:
    """A kernel's candidates as arrays: unknowns ``S + (16, 6)`` and in-domain solutions ``S + (16,)``."""
    stack = k["ops"].stack
    cands = np.moveaxis(np.array([stack(c) for c in k["cands"]], dtype=np.float64), (0, 1), (-2, -1))
    return cands, np.moveaxis(stack(k["closes"]) & stack(k["inside"]), 0, -1)


def _choose(o, p: Mapping, k: dict) -> dict:
    """From the kernel's candidates: the chosen solution, its status, points, residual."""
    valid = [o.and_(c, i) for c, i in zip(k["closes"], k["inside"])]
    chosen = o.argmin_valid(k["costs"], valid)
    n_sol = o.count(valid)
    found = n_sol > 0
    unknowns = {name: o.where(found, v, math.nan) for name, v in zip(UNKNOWNS, o.pick(chosen, k["cands"]))}
    loop_U = k["loop_U"]
    margin_S = o.choose(chosen // 8, [l.margin for l in k["loops_S"]])
    gimbal = o.choose(chosen // 4, k["gimbals"])
    singular = o.or_(loop_U.free, *(l.free for l in k["loops_S"]), o.not_(k["has_arm"]),
                     abs(p["xUprightU"]) <= LENGTH_TOL, loop_U.margin <= TOGGLE_TOL, margin_S <= TOGGLE_TOL)
    pts = _forward(o, p, unknowns)
    return {"status": o.where(found, o.where(singular, STATUS_SINGULAR, STATUS_OK), STATUS_INFEASIBLE),
            "unknowns": unknowns, "n_solutions": n_sol, "chosen": chosen, "points": pts,
            "residual": _residual(o, pts), "angles_unique": o.not_(o.and_(gimbal, found))}


def _principal(angle):
    """Shift angles into ``(-pi, pi]``."""
    return PI - (PI - np.asarray(angle)) % TWO_PI
