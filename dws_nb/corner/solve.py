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
at a toggle).  At each rack, :mod:`dws_nb.corner.reach` finds the reach exactly: the
lower-arm interval about the design angle on which both loops close and the travel (the
wheel centre's z displacement, + = bump) rises, with the travels at its ends (once per
design and rack, cached; many racks at once, vectorised).  A target outside them is
infeasible at once, and its message says where the reach ends (and, if the design's
assembly meets that travel elsewhere at this rack, that it is not connected to the design
position and what lies between).  A target inside is met on the reach: a safeguarded
Newton iteration on ``theta`` (analytic derivative, bisection fallback inside the bracket
of the reach's two samples around the target; next to an end of the reach, in the square
root of the distance to the toggle or fold) from a cubic Hermite inverse of those samples
solves it to :data:`TRAVEL_TOL_MM`: a first step that meets it to :data:`UNPOLISHED_TOL_MM`
is kept, else one more Newton step polishes the root (residuals 1e-13 to 5e-11 mm).
Every point is solved on its own, so a sweep does not depend on its order.

Velocities are analytic: for a unit rate of ``theta`` the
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
    CHUNK, MAX_STEPS, MIN_TRAVEL_RATE_MM_PER_RAD, STEEP_TRAVEL_TOL_MM, TOGGLE_TOL_MM, TRAVEL_TOL_MM, UNPOLISHED_TOL_MM,
    _Model, model,
)
from .reach import reach, reach_at
from .result import CornerPose

__all__ = ["solve", "solve_lca_angle"]

Array = NDArray[np.float64]


# --------------------------------------------------------------------------------------
# The travel root
# --------------------------------------------------------------------------------------

_EPS = np.finfo(float).eps


def _out_of_reach(o, travel, R):
    """Where the travel target lies outside the reach ``R`` (its row, or rows per element),
    and on which side: ``(out, above, empty)`` (``empty``: the reach is)."""
    above = travel > R["travel_hi"]
    empty = o.or_(R["empty"], o.not_(R["travel_lo"] == R["travel_lo"]))
    out = o.or_(empty, o.and_(above, travel - R["travel_hi"] > TRAVEL_TOL_MM),
                o.and_(o.not_(above), R["travel_lo"] - travel > TRAVEL_TOL_MM))
    return out, above, empty


def _failure(o, R, above, empty):
    """For targets outside the reach ``R`` (:func:`_out_of_reach`): the failure kind, the
    travel and the angle where the reach ends on the target's side."""
    fail = o.where(empty, R["empty_kind"], o.where(above, R["kind_hi"], R["kind_lo"]))
    reach = o.where(empty, math.nan, o.where(above, R["travel_hi"], R["travel_lo"]))
    limit = o.where(empty, math.nan, o.where(above, R["theta_hi"], R["theta_lo"]))
    return fail, reach, limit


def _guess(o, travel, T0, T1, th0, th1, s0, s1):
    """The starting angle in the sample cell ``[th0, th1]`` (travels ``T0 <= travel <= T1``,
    d theta / d travel ``s0``, ``s1``): cubic Hermite inverse interpolation; where a slope is
    undefined (an end of the reach at a fold of the travel), the inverse of a parabola with
    its vertex there."""
    h = T1 - T0
    t = o.minimum(o.maximum(o.div(travel - T0, h, 0.0), 0.0), 1.0)
    t2 = t * t
    t3 = t2 * t
    herm = (2 * t3 - 3 * t2 + 1) * th0 + (t3 - 2 * t2 + t) * h * s0 + (-2 * t3 + 3 * t2) * th1 + (t3 - t2) * h * s1
    herm = o.minimum(o.maximum(herm, th0), th1)
    if o.is_array and not np.isnan(s0 + s1).any():  # (no cell next to a fold: the common case)
        return herm
    # at a fold the travel is quadratic in the angle: invert that
    fold_hi = th1 - (th1 - th0) * o.sqrt(1.0 - t)
    fold_lo = th0 + (th1 - th0) * o.sqrt(t)
    return o.where(s1 == s1, o.where(s0 == s0, herm, fold_lo), fold_hi)


def _step(o, x, k: dict, target_z, a, b, toggle, fold):
    """One step of the safeguarded Newton iteration at ``x`` (the pose ``k`` there) towards
    the wheel centre's height ``target_z`` inside the bracket ``(a, b)``: (met, polished
    angle, next angle, a, b).  Inside the reach the linkage closes; a point that does not
    (within round-off of an end) counts as beyond the nearer end (the reach contains 0).

    In the cell next to an end of the reach at a toggle (``toggle``: its angle, else NaN;
    None: no cell touches one)
    the travel goes like the square root of the distance to it: the Newton step is taken in
    ``u = sqrt|toggle - theta|``, where the travel is smooth (quadratic convergence); in
    the cell next to an end at a fold (``fold``: the wheel centre's height there, else NaN),
    on the square root of the travel's distance to the fold's."""
    f = k["W"][2] - target_z
    feas = k["feasible"]
    f = o.where(feas, f, o.where(x < 0.0, -1.0, 1.0))
    low = f < 0.0
    a, b = o.where(low, x, a), o.where(low, b, x)
    vz = k["vWz"]
    rising = o.and_(feas, vz > MIN_TRAVEL_RATE_MM_PER_RAD)
    newton = x - o.div(f, o.where(rising, vz, 0.0), math.nan)
    if toggle is not None and o.any(toggle == toggle):  # (most cells touch no end of the reach: skipped when none does)
        sign = o.where(toggle - x > 0.0, 1.0, -1.0)  # theta = toggle - sign u^2: d theta / d u = -2 sign u
        u = o.sqrt(abs(toggle - x))
        u_next = u + o.div(f, o.where(rising, 2.0 * sign * vz * u, 0.0), math.nan)
        newton = o.where(toggle == toggle, toggle - sign * u_next * u_next, newton)
    if fold is not None and o.any(fold == fold):
        # next to a fold (its travel ``fold``) the travel goes like the square of the distance
        # to it: Newton on sqrt|fold - travel|, which is smooth there
        d = abs(fold - (f + target_z))  # the travel's distance to the fold's, here and at the target
        d_t = abs(fold - target_z)
        step = o.div(2.0 * (d - o.sqrt(d * d_t)), o.where(rising, vz, 0.0), math.nan)
        newton = o.where(fold == fold, x + o.where(fold > target_z, 1.0, -1.0) * step, newton)
    steep = (b - a) <= 8.0 * _EPS * o.maximum(1.0, abs(x))
    af = abs(f)
    close = af <= TRAVEL_TOL_MM
    met = o.and_(feas, o.or_(close, o.and_(steep, af <= STEEP_TRAVEL_TOL_MM)))
    polish = o.where(o.and_(rising, close, newton == newton), newton, x)
    nxt = o.where(o.and_(newton > a, newton < b), newton, 0.5 * (a + b))
    return met, polish, nxt, a, b


def _ends(o, R, th0, th1, w0z):
    """For the sample cell ``[th0, th1]``: the angle of an end of the reach at a toggle that
    it touches, and the wheel centre's height at an end at a fold that it touches (else NaN;
    on arrays, None for both where no cell touches an end)."""
    hi, lo = th1 == R["theta_hi"], th0 == R["theta_lo"]
    if o.is_array and not (hi.any() or lo.any()):  # (no cell at an end of its reach: the common case)
        return None, None
    toggle_hi, toggle_lo = o.or_(R["kind_hi"] == _UPPER, R["kind_hi"] == _TIE), o.or_(R["kind_lo"] == _UPPER,
                                                                                      R["kind_lo"] == _TIE)
    toggle = o.where(o.and_(hi, toggle_hi), R["theta_hi"], o.where(o.and_(lo, toggle_lo), R["theta_lo"], math.nan))
    fold = o.where(o.and_(hi, R["kind_hi"] == _EXTREMUM), w0z + R["travel_hi"],
                   o.where(o.and_(lo, R["kind_lo"] == _EXTREMUM), w0z + R["travel_lo"], math.nan))
    return toggle, fold


def _info_out(fail, reach, limit, gap) -> dict:
    return {"theta": math.nan, "theta_met": math.nan, "converged": False, "fail": fail, "reach": reach,
            "gap": gap, "limit_theta": limit}


def _met(theta: float, theta_met: float) -> dict:
    return {"theta": theta, "theta_met": theta_met, "converged": True, "fail": _NONE, "reach": math.nan,
            "gap": math.nan, "limit_theta": math.nan}


def _solve_scalar(m: _Model, travel: float, rack: float) -> CornerPose:
    """One point: the travel root on the reach at this rack (or why there is none), by the
    same steps as :func:`_solve_array` (so that a batch equals a loop)."""
    o = V.SCALAR
    R = reach_at(m, rack)
    out, above, empty = _out_of_reach(o, travel, R)
    if out:
        fail, reach, limit = _failure(o, R, above, empty)
        info = _info_out(int(fail), float(reach), float(limit), float(R["gap0"]) if R["empty"] else math.nan)
        return _finish_scalar(m, info, travel, rack)
    KT, KTh, KS = R["knot_travel"], R["knot_theta"], R["knot_slope"]
    c = min(max(int(np.searchsorted(KT, travel, side="right")) - 1, 0), KT.size - 2)
    a, b = float(KTh[c]), float(KTh[c + 1])
    x = _guess(o, travel, float(KT[c]), float(KT[c + 1]), a, b, float(KS[c]), float(KS[c + 1]))
    target, (toggle, fold) = m.W0[2] + travel, _ends(o, R, a, b, m.W0[2])
    x0 = x
    met, polish, x, a, b = _step(o, x0, _kinematics(o, m, x0, rack), target, a, b, toggle, fold)
    if met:
        return _finish_scalar(m, _met(polish, x0), travel, rack)
    k = _kinematics(o, m, x, rack, full=True)
    if k["feasible"] and abs(k["W"][2] - target) <= UNPOLISHED_TOL_MM:
        return _finish_scalar(m, _met(x, x), travel, rack, k)
    for _ in range(MAX_STEPS):
        met, polish, nxt, a, b = _step(o, x, _kinematics(o, m, x, rack), target, a, b, toggle, fold)
        if met:
            return _finish_scalar(m, _met(polish, x), travel, rack)
        x = nxt
    return _finish_scalar(m, _info_out(_NONE, math.nan, math.nan, math.nan), travel, rack)


def _root_array(m: _Model, travel: Array, rack: Array, steps: int = MAX_STEPS):
    """The travel roots of :func:`_solve_array`, on 1-D arrays: the reach once per distinct
    rack, then the iteration on the elements inside it, only on those not yet met, for at
    most ``steps`` evaluations: the info, and what :func:`_iterate` leaves."""
    o = V.ARRAY
    n = travel.size
    if n == 0:
        return _info_out(np.zeros(0, np.int8), *(np.zeros(0),) * 3) | {"theta": np.zeros(0), "theta_met": np.zeros(0),
                                                                          "converged": np.zeros(0, bool)}, None
    one = rack[0] == rack.min() == rack.max()  # one rack (a travel sweep): its row, per element by broadcasting
    if one:
        R = reach_at(m, float(rack[0]))
    else:
        uniq, inv = np.unique(rack, return_inverse=True)
        Rr = reach(m, uniq)
        R = {key: Rr[key][inv] for key in ("travel_lo", "travel_hi", "theta_lo", "theta_hi", "kind_lo", "kind_hi",
                                           "empty", "empty_kind", "gap0")}
    out, above, empty = _out_of_reach(o, travel, R)
    info = {"theta": np.full(n, np.nan), "theta_met": np.full(n, np.nan), "converged": np.zeros(n, bool)}
    if out.any():
        fail, reach_t, limit = _failure(o, R, above, empty)
        info.update(fail=np.where(out, fail, _NONE).astype(np.int8), reach=np.where(out, reach_t, np.nan),
                    gap=np.where(out & R["empty"], R["gap0"], np.nan), limit_theta=np.where(out, limit, np.nan))
        idx = np.flatnonzero(~out)
        if not idx.size:
            return info, None
        t, r = travel[idx], rack[idx]
    else:  # every target inside its reach (the common sweep): nothing failed, nothing to gather
        info.update(fail=np.zeros(n, np.int8), reach=np.full(n, np.nan), gap=np.full(n, np.nan),
                    limit_theta=np.full(n, np.nan))
        idx, t, r = np.arange(n), travel, rack
    if one:
        KT, KTh, KS = R["knot_travel"], R["knot_theta"], R["knot_slope"]
        c = np.minimum(np.maximum(np.searchsorted(KT, t, side="right") - 1, 0), KT.size - 2)
        at = lambda K, j: K[j]  # noqa: E731
        R_in = R
    else:
        KT, KTh, KS = Rr["knot_travel"], Rr["knot_theta"], Rr["knot_slope"]
        row = inv[idx]
        lo, hi = np.zeros(idx.size, np.intp), np.full(idx.size, KT.shape[1] - 1)
        while True:  # per element, the sample cell of its target: KT[lo] <= t < KT[hi]
            wide = hi - lo > 1
            if not wide.any():
                break
            mid = (lo + hi) // 2
            go = KT[row, mid] <= t
            lo, hi = np.where(wide & go, mid, lo), np.where(wide & ~go, mid, hi)
        c = np.minimum(np.maximum(lo, 0), KT.shape[1] - 2)
        at = lambda K, j: K[row, j]  # noqa: E731
        R_in = {key: R[key][idx] for key in ("theta_lo", "theta_hi", "kind_lo", "kind_hi", "travel_lo", "travel_hi")}
    a, b = at(KTh, c), at(KTh, c + 1)
    x = _guess(o, t, at(KT, c), at(KT, c + 1), a, b, at(KS, c), at(KS, c + 1))
    ends = _ends(o, R_in, a, b, m.W0[2])
    return info, _iterate(m, info, idx, t, r, x, a, b, ends, steps)


def _iterate(m: _Model, info: dict, idx, t, r, x, a, b, ends, steps: int):
    """The Newton iteration on the elements ``idx`` (their targets, racks, angles, brackets
    and the ends their cells touch, see :func:`_ends`), at most ``steps`` evaluations; those
    met go into ``info``.  The rest after the last step: ``(idx, t, r, next angle, a, b,
    ends)``, or None."""
    o = V.ARRAY
    for _ in range(steps):
        met, polish, nxt, a, b = _step(o, x, _kinematics(o, m, x, r), m.W0[2] + t, a, b, *ends)
        if not met.any():  # (the first step from the guesses, as a rule: nothing to gather)
            x = nxt
            continue
        done = idx[met]
        info["theta"][done], info["theta_met"][done], info["converged"][done] = polish[met], x[met], True
        keep = ~met
        if not keep.any():
            return None
        idx, t, r, x, a, b = idx[keep], t[keep], r[keep], nxt[keep], a[keep], b[keep]
        ends = tuple(None if e is None else e[keep] for e in ends)
    return idx, t, r, x, a, b, ends


def _solve_array(m: _Model, travel: Array, rack: Array) -> tuple[dict, dict, Array]:
    """One block: the travel roots, then every output of the pose.  After one Newton step
    from the starting guess the pose is evaluated in full at once; where that step met the
    target to :data:`UNPOLISHED_TOL_MM` it is kept (no polishing evaluation: one basic pose
    fewer per element), elsewhere the iteration goes on and those are evaluated again."""
    info, rest = _root_array(m, travel, rack, steps=1)
    if rest is not None:
        idx, t, r, x, a, b, ends = rest
        info["theta"][idx], info["theta_met"][idx] = x, x
    k = _kinematics(V.ARRAY, m, info["theta"], rack, full=True)
    if rest is not None:
        at = slice(None) if idx.size == travel.size else idx  # (every element: views, no gathers)
        f = k["W"][2][at] - (m.W0[2] + t)
        good = k["feasible"][at] & (np.abs(f) <= UNPOLISHED_TOL_MM)
        info["converged"][idx[good]] = True
        bad = ~good
        if bad.any():
            sub = idx[bad]
            info["theta"][sub] = info["theta_met"][sub] = np.nan
            rest_ends = tuple(None if e is None else e[bad] for e in ends)
            _iterate(m, info, sub, t[bad], r[bad], x[bad], a[bad], b[bad], rest_ends, MAX_STEPS)
            again = sub[info["converged"][sub]]
            _scatter(k, _kinematics(V.ARRAY, m, info["theta"][again], rack[again], full=True), again)
    return _finish_array(m, info, travel, rack, k)


def _scatter(k: dict, sub: dict, idx) -> None:
    """Put the poses ``sub`` (of the elements ``idx``) into ``k``, in place."""
    def put(c, v):
        if np.ndim(c) == 0 and np.ndim(v) == 0 and c == v:  # a constant (the rack's x, z)
            return c
        c = np.array(np.broadcast_to(c, k["feasible"].shape))
        c[idx] = v
        return c

    for n, v in sub.items():
        k[n] = tuple(put(c, w) for c, w in zip(k[n], v)) if isinstance(v, tuple) else put(k[n], v)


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
        return _solve_scalar(m, float(t), float(r))
    tf = np.ascontiguousarray(np.broadcast_to(t, shape), dtype=np.float64).reshape(-1)
    rf = np.ascontiguousarray(np.broadcast_to(r, shape), dtype=np.float64).reshape(-1)
    return solve_flat(m, tf, rf, shape)


def solve_flat(m: _Model, travel: Array, rack: Array, shape: tuple | None = None) -> CornerPose:
    """:func:`solve` on inputs already checked: the prepared model, ``travel`` and ``rack``
    contiguous float64 1-D arrays of one size (finite, as :func:`inputs` gives them), the
    result in ``shape`` (default: theirs)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        parts = [_solve_array(m, travel[s], rack[s]) for s in _blocks(travel.size)]
    return _join(m, parts, travel, rack, travel.shape if shape is None else shape)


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
    if o.is_array and not (toggle_u | toggle_t | flat).any():  # (no pose singular: the common case)
        return np.where(converged, STATUS_OK, STATUS_INFEASIBLE), np.zeros(np.shape(converged), np.int8)
    kind = o.where(toggle_u, _UPPER, o.where(toggle_t, _TIE, o.where(flat, _EXTREMUM, _NONE)))
    singular = o.or_(toggle_u, toggle_t, flat)
    code = o.where(converged, o.where(singular, STATUS_SINGULAR, STATUS_OK), STATUS_INFEASIBLE)
    return code, o.where(converged, kind, _NONE)


_NAN3 = (math.nan, math.nan, math.nan)


def _finish_scalar(m: _Model, info: dict, travel: float, rack: float, k: dict | None = None) -> CornerPose:
    o = V.SCALAR
    if info["converged"]:
        if k is None:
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


def _finish_array(m: _Model, info: dict, travel: Array, rack: Array, k: dict | None = None) -> tuple[dict, dict, Array]:
    """Status and rates of the poses at ``info["theta"]`` (``k``: their full evaluation, if done)."""
    o = V.ARRAY
    if k is None:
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
    if len(parts) == 1 and len(shape) == 1:  # one block, already in shape (constants stay scalars)
        k = {n: v for n, v in parts[0][0].items() if n != "feasible"}
        return CornerPose(design=m.design, travel_mm=travel, rack_mm=rack, status_code=parts[0][2], _k=k,
                          _info=parts[0][1])

    def cat(values):
        if isinstance(values[0], tuple):
            return tuple(cat([v[j] for v in values]) for j in range(3))
        arrs = [np.broadcast_to(np.asarray(v), np.shape(p[2])) for v, p in zip(values, parts)]
        return (arrs[0] if len(arrs) == 1 else np.concatenate(arrs)).reshape(shape)

    keys = [n for n, v in parts[0][0].items() if n not in ("feasible",)]
    k = {n: cat([p[0][n] for p in parts]) for n in keys}
    info = {n: cat([p[1][n] for p in parts]) for n in parts[0][1]}
    code = (parts[0][2] if len(parts) == 1 else np.concatenate([p[2] for p in parts])).reshape(shape)
    return CornerPose(design=m.design, travel_mm=travel.reshape(shape), rack_mm=rack.reshape(shape),
                      status_code=code, _k=k, _info=info)
