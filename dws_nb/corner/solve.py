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
per mm of travel (at fixed rack), which :mod:`dws_nb.corner.metrics` uses.

The kernels are written once over the ``ops`` namespaces of :mod:`dws_nb._ops`: Python
floats for one pose, numpy arrays (in cache-sized blocks) for many.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _ops as V
from ..geometry import as_finite, broadcast_shape
from .._status import STATUS_INFEASIBLE, STATUS_OK, STATUS_SINGULAR
from .design import Design
from .kinematics import CLOSE_TOL_MM, _EXTREMUM, _NONE, _TIE, _UPPER, _kinematics
from .model import (
    BRACKET_TOL_RAD, CHUNK, FOLD_CHECK_FRACTIONS, MAX_FOLD_CHECKS, MAX_STEPS, MIN_TRAVEL_RATE_MM_PER_RAD,
    TOGGLE_TOL_MM, TRAVEL_TOL_MM, _guess, _Model, model,
)
from .result import CornerPose

__all__ = ["solve", "solve_lca_angle"]

Array = NDArray[np.float64]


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



def _model(design: Design) -> _Model:
    if not isinstance(design, Design):
        raise ValueError(f"design must be a dws_nb Design, got {type(design).__name__}")
    return model(design)


def inputs(travel_mm, rack_mm, names=("travel_mm", "rack_mm")):
    vals = [as_finite(v, name) for v, name in zip((travel_mm, rack_mm), names)]
    return vals[0], vals[1], broadcast_shape({n: v.shape for n, v in zip(names, vals)})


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
        :func:`dws_nb.corner.metrics.compute` turns into the outputs of CONVENTIONS.md.  The
        branch is the design's assembly everywhere (no dependence on the order of the
        inputs).

    Raises
    ------
    ValueError
        ``design`` is not a Design, or the inputs are not finite numbers or do not broadcast.
    """
    m = _model(design)
    t, r, shape = inputs(travel_mm, rack_mm)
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
    m = _model(design)
    th, r, shape = inputs(lca_angle_rad, rack_mm, ("lca_angle_rad", "rack_mm"))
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
