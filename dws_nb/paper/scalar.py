"""The paper's solve for one parameter set, written out in :mod:`math`: what ``solve_paper`` runs.

Why a second kernel beside :func:`dws_nb.paper.kernel._solve`: that one is written once
over an ``ops`` namespace so that it runs on floats and on arrays, and for one parameter
set most of its time goes to the namespace itself (some 150 small calls: ``o.where``,
``o.maximum``, tuples of components, roots and poses packed for the array consumers),
not to the few hundred floating-point operations of the closed form.  This module is
the same computation as straight-line Python on floats: the same formulas in the same
order (so the same bits), with what only arrays need left out (masks, selects, the
packing) and the branches taken as plain ``if``.

How the two are tied: ``tests/test_paper_scalar.py`` checks that :func:`solve` returns, bit for
bit, what ``kernel._solve(ops.SCALAR, ...)`` returns (status, count, choice, unknowns,
gimbal flag, points, residual, the listed solutions) on 100,000 random parameter sets
and on the singular cases (toggle, gimbal lock, no steering arm, no upright), and
``kernel._solve`` is itself checked against the 16-candidate reference ``kernel._kernel``
there.  A change to the closed form is made in ``kernel.py`` first and then here; the
test fails until the two agree again.
"""

from __future__ import annotations

from math import acos, atan2, copysign, cos, floor, hypot, inf, sin, sqrt
from typing import Mapping

from .._status import STATUS_INFEASIBLE, STATUS_OK, STATUS_SINGULAR
from .kernel import _HIGHS, _INV_TWO_PI, _LOWS, _NAN6, _TINY
from .model import CLOSE_TOL, GIMBAL_TOL, LENGTH_TOL, PI, POINTS, TOGGLE_TOL, TWO_PI, UNKNOWNS

_HALF_PI = PI / 2
# the domain of each unknown after beta_cuc: (low, high), high None for a full turn
(_LO1, _LO2, _LO3, _LO4, _LO5), (_HI1, _HI2, _HI3, _HI4, _HI5) = _LOWS[1:], _HIGHS[1:]
assert _HI4 is None and None not in (_HI1, _HI2, _HI3, _HI5)  # beta_cr is the one full turn
assert UNKNOWNS == ("beta_cuc", "alpha_lcu", "beta_lcu", "gamma_lcu", "beta_cr", "gamma_cr")  # solve_flat's dict


def _circle_sphere(c0, c1, c2, e10, e11, e12, e20, e21, e22, r, s0, s1, s2, R):
    """:func:`kernel._circle_sphere` on floats: ``(x, cm, sm, sx, gap, margin, free, short, A, B)``,
    the cosine of the half angle, of the mid angle, their sines, and the loop's diagnostics."""
    d0, d1, d2 = c0 - s0, c1 - s1, c2 - s2
    A = 2.0 * r * (d0 * e10 + d1 * e11 + d2 * e12)
    B = 2.0 * r * (d0 * e20 + d1 * e21 + d2 * e22)
    base = d0 * d0 + d1 * d1 + d2 * d2 + r * r
    rho = hypot(A, B)
    q = base - rho
    dmin = sqrt(0.0 if 0.0 > q else q)
    dmax = sqrt(base + rho)
    Rabs = abs(R)
    gap_a, gap_b = dmin - Rabs, Rabs - dmax
    gap = gap_b if gap_b > gap_a else gap_a
    gap = 0.0 if 0.0 > gap else gap
    mar_a, mar_b = Rabs - dmin, dmax - Rabs
    margin = mar_b if mar_b < mar_a else mar_a
    if rho == 0.0:
        x, cm, sm = 1.0, copysign(1.0, A), B / 1.0
    else:
        x = (R * R - base) / rho
        x = -1.0 if x < -1.0 else 1.0 if x > 1.0 else x
        cm, sm = A / rho, B / rho
    return x, cm, sm, sqrt(1.0 - x * x), gap, margin, dmax - dmin <= TOGGLE_TOL, Rabs < dmin, A, B


#: The keys of ``kernel._solve``'s result, in its order: the entries of :func:`solve_flat`'s tuple.
KEYS = ("status", "unknowns", "n_solutions", "chosen", "points", "residual", "angles_unique", "found")
# where UprightU, UCAout, UprightS and Rodout start in forward's flat tuple of points
_UU, _UO, _US, _RO = (3 * POINTS.index(n) for n in ("UprightU", "UCAout", "UprightS", "Rodout"))


def solve(p: Mapping[str, float], ref: tuple) -> dict:
    """What ``kernel._solve(ops.SCALAR, p, ref)`` returns, for Python-float parameters ``p``:
    :func:`solve_flat`'s values by name, the points as ``name -> (x, y, z)``.  The form in
    which tests/test_paper_scalar.py holds this kernel to the ops kernel bit for bit;
    ``solve_paper`` runs :func:`solve_flat`."""
    out = dict(zip(KEYS, solve_flat(p, ref)))
    flat = out["points"]
    out["points"] = {n: flat[3 * i:3 * i + 3] for i, n in enumerate(POINTS)}
    return out


def solve_flat(p: Mapping[str, float], ref: tuple) -> tuple:
    """:func:`solve`'s values as a tuple in ``KEYS`` order, the points as :func:`forward`'s flat
    tuple (what ``solve_paper`` runs: it packs the points into arrays only when they are read)."""
    beta = p["beta"]
    cb, sb = cos(beta), sin(beta)
    txl = p["txlcu"]
    L0, L1, L2 = txl * cb, p["tylcu"], -txl * sb
    ca, sa = cos(p["alpha_cuc"]), sin(p["alpha_cuc"])
    cg, sg = cos(p["gamma_cuc"]), sin(p["gamma_cuc"])
    e20, e21, e22 = -sg * ca, cg * ca, sa
    e30, e31, e32 = sg * sa, -cg * sa, ca
    xU, xUU, yU = p["xUCAout"], p["xUprightU"], p["yUCAout"]
    cU0, cU1, cU2 = yU * e20 + p["txcuc"], yU * e21 + p["tycuc"], yU * e22 + p["tzcuc"]
    x, cm, sm, sx, gap_U, margin_U, free_U, _, A, B = _circle_sphere(
        cU0, cU1, cU2, cg, sg, 0.0, -e30, -e31, -e32, xU, L0, L1, L2, xUU)
    toggle_U = margin_U <= TOGGLE_TOL
    yS, zS = p["yUprightS"], p["zUprightS"]
    rho_S = hypot(yS, zS)
    has_arm = rho_S > LENGTH_TOL
    # the choice so far: cost, candidate number k, six unknowns, gimbal, tie-rod margin
    best, chosen, values, gimbal_c, margin_c = inf, 0, _NAN6, False, inf
    found, free_S = [], False
    if gap_U <= CLOSE_TOL:
        distinct_U = margin_U > TOGGLE_TOL
        sign_u = -1.0 if xUU < 0.0 else 1.0
        xS, xR = p["xUprightS"], p["xRodout"]
        cos_l = yS / rho_S if rho_S != 0.0 else 1.0
        sin_l = zS / rho_S if rho_S != 0.0 else 0.0
        tc0, tc1, tc2 = p["txcr"], p["tycr"], p["tzcr"]
        sign_r = -1.0 if xR < 0.0 else 1.0
        cc, ss, sc, cs = cm * x, sm * sx, sm * x, cm * sx
        half, mid = acos(x), atan2(B, A)
        for i in (0, 1):
            if i:
                if not distinct_U:
                    break
                b, cos_b, sin_b = mid + half, cc - ss, sc + cs
            else:
                b, cos_b, sin_b = mid - half, cc + ss, sc - cs
            b = b - TWO_PI * floor((b - _LOWS[0]) * _INV_TWO_PI)
            if not b <= _HIGHS[0]:
                continue
            s1, s3 = xU * cos_b, -xU * sin_b
            w0 = cU0 + s1 * cg + s3 * e30 - L0
            w1 = cU1 + s1 * sg + s3 * e31 - L1
            w2 = cU2 + s3 * e32 - L2
            n = sqrt(w0 * w0 + w1 * w1 + w2 * w2)
            k = sign_u / (_TINY if _TINY > n else n)
            u0, u1, u2 = w0 * k, w1 * k, w2 * k
            if abs(u1) < 0.9:
                h0, h1, h2 = u2, 0.0, -u0
            else:
                h0, h1, h2 = 0.0, -u2, u1
            n = sqrt(h0 * h0 + h1 * h1 + h2 * h2)
            k = 1.0 / (_TINY if _TINY > n else n)
            p0, p1, p2 = h0 * k, h1 * k, h2 * k
            q0, q1, q2 = u1 * p2 - u2 * p1, u2 * p0 - u0 * p2, u0 * p1 - u1 * p0
            cS0, cS1, cS2 = L0 + xS * u0, L1 + xS * u1, L2 + xS * u2
            xs, cms, sms, sxs, gap_S, margin_S, free, _, _, _ = _circle_sphere(
                cS0, cS1, cS2, p0, p1, p2, q0, q1, q2, rho_S, tc0, tc1, tc2, xR)
            free_S = free_S or free
            if not gap_S <= CLOSE_TOL:
                continue
            toggle = toggle_U or margin_S <= TOGGLE_TOL
            ul0, ul2 = u0 * cb - u2 * sb, u0 * sb + u2 * cb
            pl0, pl2 = p0 * cb - p2 * sb, p0 * sb + p2 * cb
            ql0, ql2 = q0 * cb - q2 * sb, q0 * sb + q2 * cb
            g_root = atan2(u1, ul0)  # the upright's gamma in both poses (but at gimbal lock)
            m_root = g_root < _LO3 or g_root > _HI3
            cc2, ss2, sc2, cs2 = cms * xs, sms * sxs, sms * xs, cms * sxs
            d = b - ref[0]
            cost_b = d * d
            for j in (0, 1):
                if j:
                    if not margin_S > TOGGLE_TOL:
                        break
                    cph, sph = cc2 - ss2, sc2 + cs2
                else:
                    cph, sph = cc2 + ss2, sc2 - cs2
                c2, s2 = cos_l * cph + sin_l * sph, cos_l * sph - sin_l * cph
                # the upright's first ZYX triple (kernel._euler_zyx), then the one that can be inside
                # (each value by the same operations; alpha's computed only if the others are inside)
                R21, R22 = c2 * pl2 + s2 * ql2, c2 * ql2 - s2 * pl2
                cbu = hypot(R21, R22)
                gimbal_up = cbu < GIMBAL_TOL
                if gimbal_up:
                    R01, R11 = c2 * pl0 + s2 * ql0, c2 * p1 + s2 * q1
                    sign = 1.0 if -ul2 < 0.0 else -1.0
                    sigma = atan2(-sign * R01, R11)
                    excess = sigma - _HALF_PI if sigma > _HALF_PI else sigma + _HALF_PI if sigma < -_HALF_PI else 0.0
                    a_u, b_u, g_u = sigma - excess, -sign * _HALF_PI, sign * excess
                    m = g_u < _LO3 or g_u > _HI3
                    if m:
                        continue
                else:
                    b_u, g_u, m = atan2(-ul2, cbu), g_root, m_root
                    if m:
                        b_u, g_u = PI - b_u, g_u + PI
                b_u = b_u - TWO_PI * floor((b_u - _LO2) * _INV_TWO_PI)
                g_u = g_u - TWO_PI * floor((g_u - _LO3) * _INV_TWO_PI)
                if not (b_u <= _HI2 and g_u <= _HI3):
                    continue
                if not gimbal_up:
                    a_u = atan2(R21, R22)
                    if m:
                        a_u = a_u + PI
                a_u = a_u - TWO_PI * floor((a_u - _LO1) * _INV_TWO_PI)
                if not a_u <= _HI1:
                    continue
                d1, d2, d3 = a_u - ref[1], b_u - ref[2], g_u - ref[3]
                cost_up = d1 * d1 + d2 * d2 + d3 * d3
                # the rod (kernel._rod_angles), UprightS - Rodin along it
                rc, rs = rho_S * cph, rho_S * sph
                r0 = sign_r * (rc * p0 + rs * q0 + cS0 - tc0)
                r1 = sign_r * (rc * p1 + rs * q1 + cS1 - tc1)
                r2 = sign_r * (rc * p2 + rs * q2 + cS2 - tc2)
                horizontal = hypot(r0, r1)
                gimbal_rod = horizontal <= GIMBAL_TOL * hypot(horizontal, r2)
                b_r, g_r = atan2(-r2, horizontal), 0.0 if gimbal_rod else atan2(r1, r0)
                nr = g_r < _LO5 or g_r > _HI5
                if nr:
                    if gimbal_rod:
                        continue
                    b_r, g_r = PI - b_r, g_r + PI
                b_r = b_r - TWO_PI * floor((b_r - _LO4) * _INV_TWO_PI)
                g_r = g_r - TWO_PI * floor((g_r - _LO5) * _INV_TWO_PI)
                if not g_r <= _HI5:
                    continue
                d4, d5 = b_r - ref[4], g_r - ref[5]
                cost = (cost_b + cost_up) + (d4 * d4 + d5 * d5)
                k = (i * 2 + j) * 4 + m * 2 + nr
                gimbal = gimbal_up or gimbal_rod
                vals = (b, a_u, b_u, g_u, b_r, g_r)
                if cost < best:
                    best, chosen, values, gimbal_c, margin_c = cost, k, vals, gimbal, margin_S
                found.append((k, vals, toggle, gimbal))
    if not found:
        values = _NAN6
    v0, v1, v2, v3, v4, v5 = values
    unknowns = {"beta_cuc": v0, "alpha_lcu": v1, "beta_lcu": v2, "gamma_lcu": v3, "beta_cr": v4, "gamma_cr": v5}
    pts = forward(p, values, (ca, sa, cg, sg, cb, sb))
    if not found:
        status = STATUS_INFEASIBLE
    elif (free_U or free_S or not has_arm or abs(xUU) <= LENGTH_TOL or toggle_U or margin_c <= TOGGLE_TOL):
        status = STATUS_SINGULAR
    else:
        status = STATUS_OK
    return status, unknowns, len(found), chosen, pts, residual(pts), not (gimbal_c and found), found


def residual(f: tuple):
    """``kernel._residual`` of :func:`forward`'s flat tuple of points."""
    return max(abs(f[_UU] - f[_UO]), abs(f[_UU + 1] - f[_UO + 1]), abs(f[_UU + 2] - f[_UO + 2]),
               abs(f[_US] - f[_RO]), abs(f[_US + 1] - f[_RO + 1]), abs(f[_US + 2] - f[_RO + 2]))


def forward(p: Mapping[str, float], u: tuple, trig: tuple) -> tuple:
    """What ``kernel._forward(ops.SCALAR, p, u)`` returns, for the unknowns ``u`` (a tuple in
    ``UNKNOWNS`` order), flat: the 33 coordinates of the points in ``POINTS`` order;
    ``trig``: cos and sin of ``alpha_cuc``, ``gamma_cuc`` and ``beta``."""
    ca, sa, cg, sg, cB, sB = trig
    b_cuc, a_lcu, b_lcu, g_lcu, b_cr, g_cr = u
    cb, sb = cos(b_cuc), sin(b_cuc)
    x0, x1, x2 = cg * cb - sg * sa * sb, sg * cb + cg * sa * sb, -ca * sb
    y0, y1, y2 = -sg * ca, cg * ca, sa
    t0, t1, t2 = p["txcuc"], p["tycuc"], p["tzcuc"]
    xU, yU, yR = p["xUCAout"], p["yUCAout"], p["yUCAinR"]
    # the upright's rot3D(a, b, g) (kernel._zyx_matrix), carried by the lower arm's rotY(beta)
    ca_, sa_, cb_, sb_, cg_, sg_ = cos(a_lcu), sin(a_lcu), cos(b_lcu), sin(b_lcu), cos(g_lcu), sin(g_lcu)
    a0, a1, a2 = cg_ * cb_, cg_ * sb_ * sa_ - sg_ * ca_, cg_ * sb_ * ca_ + sg_ * sa_
    m0, m1, m2 = sg_ * cb_, sg_ * sb_ * sa_ + cg_ * ca_, sg_ * sb_ * ca_ - cg_ * sa_
    c0, c1, c2 = -sb_, cb_ * sa_, cb_ * ca_
    R00, R01, R02 = cB * a0 + sB * c0, cB * a1 + sB * c1, cB * a2 + sB * c2
    R20, R21, R22 = cB * c0 - sB * a0, cB * c1 - sB * a1, cB * c2 - sB * a2
    txl = p["txlcu"]
    L0, L1, L2 = txl * cB, p["tylcu"], -txl * sB
    xUU, xR = p["xUprightU"], p["xRodout"]
    xS, yS, zS = p["xUprightS"], p["yUprightS"], p["zUprightS"]
    cbr, sbr, cgr, sgr = cos(b_cr), sin(b_cr), cos(g_cr), sin(g_cr)
    r0, r1, r2 = p["txcr"], p["tycr"], p["tzcr"]
    xL = p["xLCAout"]
    return (
        t0, t1, t2,  # UCAinF
        0.0 * x0 + yR * y0 + t0, 0.0 * x1 + yR * y1 + t1, 0.0 * x2 + yR * y2 + t2,  # UCAinR
        xU * x0 + yU * y0 + t0, xU * x1 + yU * y1 + t1, xU * x2 + yU * y2 + t2,  # UCAout
        0.0, 0.0, 0.0,  # LCAinF
        0.0, p["yLCAinR"], 0.0,  # LCAinR
        xL * cB, p["yLCAout"], -xL * sB,  # LCAout
        L0, L1, L2,  # UprightL
        R00 * xUU + L0, m0 * xUU + L1, R20 * xUU + L2,  # UprightU
        R00 * xS + R01 * yS + R02 * zS + L0, m0 * xS + m1 * yS + m2 * zS + L1,
        R20 * xS + R21 * yS + R22 * zS + L2,  # UprightS
        r0, r1, r2,  # Rodin
        cgr * cbr * xR + r0, sgr * cbr * xR + r1, -sbr * xR + r2,  # Rodout
    )


def points(p: Mapping[str, float], u: tuple) -> tuple:
    """:func:`forward` with the cosines and sines it takes computed here."""
    a, g, b = p["alpha_cuc"], p["gamma_cuc"], p["beta"]
    return forward(p, u, (cos(a), sin(a), cos(g), sin(g), cos(b), sin(b)))
