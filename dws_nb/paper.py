"""The seed paper's double wishbone model, faithfully, and an exact solver for it.

Everything here keeps the paper's names (sections 3.2-3.4, 4, 5.1, 6 and Table 2) and
its frame: x lateral (outboard), y longitudinal, z up, lengths in unit-less "units",
angles in radians (see CONVENTIONS.md).  The frames map each component's local frame
into the chassis frame (``local2chassis``), acting on points ``(..., 3)``; the paper's
homogeneous ``[x, y, z, 1]`` is implicit in :func:`dws_nb.geometry.transform_points`.

The paper solves the six closed-loop equations with NSolve inside the angle domain
``cons``.  :func:`solve_paper` replaces NSolve by an exact enumeration:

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
the literal equations is at round-off level.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import os
from concurrent.futures import ThreadPoolExecutor
from functools import cached_property
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _ops as V
from ._status import STATUS_INFEASIBLE, STATUS_OK, STATUS_SINGULAR, StatusMixin
from .geometry import (
    as_finite,
    homogeneous,
    rot3D,
    rot3DZXY,
    transform_points,
)

Array = NDArray[np.float64]
PI = np.pi
TWO_PI = 2.0 * np.pi

# --------------------------------------------------------------------------------------
# Table 2: parameters, baseline, ranges, and what a student needs to know about each
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Parameter:
    """One Table 2 parameter: its name, symbol, baseline value, slider range and help."""

    name: str
    symbol: str
    baseline: float
    low: float
    high: float
    group: str
    unit: str
    help: str


_L = (-5.0, 5.0)  # Table 2 range of every length
_A = (-PI, PI)  # Table 2 range of every angle

PARAMETERS: tuple[Parameter, ...] = (
    Parameter("xUCAout", "x_UCAout", 2.0, *_L, "upper arm", "units",
              "Length of the upper arm: x of its outer joint in the arm's frame."),
    Parameter("yUCAout", "y_UCAout", 1.0, *_L, "upper arm", "units",
              "Fore-aft position of the upper arm's outer joint along its hinge."),
    Parameter("yUCAinR", "y_UCAinR", 2.0, *_L, "upper arm", "units",
              "Spacing of the upper arm's two inner pivots along its hinge."),
    Parameter("alpha_cuc", "α_cuc", 0.0, *_A, "upper arm", "rad",
              "Tilt of the upper arm's hinge about x (ZXY order)."),
    Parameter("gamma_cuc", "γ_cuc", 0.0, *_A, "upper arm", "rad",
              "Turn of the upper arm's hinge about z (ZXY order)."),
    Parameter("xLCAout", "x_LCAout", 2.0, *_L, "lower arm", "units",
              "Length of the lower arm: x of its outer joint in the arm's frame."),
    Parameter("yLCAout", "y_LCAout", 1.0, *_L, "lower arm", "units",
              "Fore-aft position of the lower arm's outer joint along its hinge."),
    Parameter("yLCAinR", "y_LCAinR", 2.0, *_L, "lower arm", "units",
              "Spacing of the lower arm's two inner pivots along its hinge."),
    Parameter("txlcu", "t_xlcu", 2.0, *_L, "upright", "units",
              "x of the upright's base (UprightL) in the lower arm's frame."),
    Parameter("tylcu", "t_ylcu", 1.0, *_L, "upright", "units",
              "y of the upright's base (UprightL) in the lower arm's frame."),
    Parameter("xUprightU", "x_UprightU", 1.2, *_L, "upright", "units",
              "Height of the upright: its upper joint along the upright's x axis."),
    Parameter("xUprightS", "x_UprightS", 0.6, *_L, "upright", "units",
              "Steering-arm point on the upright: x (along the upright)."),
    Parameter("yUprightS", "y_UprightS", 0.5, *_L, "upright", "units",
              "Steering-arm point on the upright: y (arm length, fore-aft)."),
    Parameter("zUprightS", "z_UprightS", 0.0, *_L, "upright", "units",
              "Steering-arm point on the upright: z."),
    Parameter("xRodout", "x_Rodout", 1.8, *_L, "tie rod", "units",
              "Length of the tie rod, from its inner to its outer joint."),
    Parameter("txcuc", "t_xcuc", 0.0, *_L, "chassis mounts", "units",
              "Upper arm's front inner pivot on the chassis: x."),
    Parameter("tycuc", "t_ycuc", 0.0, *_L, "chassis mounts", "units",
              "Upper arm's front inner pivot on the chassis: y."),
    Parameter("tzcuc", "t_zcuc", 2.0, *_L, "chassis mounts", "units",
              "Upper arm's front inner pivot on the chassis: z (height)."),
    Parameter("txcr", "t_xcr", 0.3, *_L, "chassis mounts", "units",
              "Tie rod's inner joint on the chassis (rack end): x."),
    Parameter("tycr", "t_ycr", 2.0, *_L, "chassis mounts", "units",
              "Tie rod's inner joint on the chassis (rack end): y."),
    Parameter("tzcr", "t_zcr", 1.0, *_L, "chassis mounts", "units",
              "Tie rod's inner joint on the chassis (rack end): z."),
    Parameter("beta", "β", -0.4, *_A, "motion", "rad",
              "Lower arm angle about its hinge: the input that moves the wheel."),
)

PARAMETER_NAMES: tuple[str, ...] = tuple(p.name for p in PARAMETERS)
BASELINE: Mapping[str, float] = {p.name: p.baseline for p in PARAMETERS}
PARAMETER_BY_NAME: Mapping[str, Parameter] = {p.name: p for p in PARAMETERS}

UNKNOWNS: tuple[str, ...] = ("beta_cuc", "alpha_lcu", "beta_lcu", "gamma_lcu", "beta_cr", "gamma_cr")

#: The paper's angle domain ``cons`` (closed intervals, rad).
DOMAIN: Mapping[str, tuple[float, float]] = {
    "beta_cuc": (-0.5, 1.0),
    "alpha_lcu": (-PI / 2, PI / 2),
    "beta_lcu": (-PI, 0.0),
    "gamma_lcu": (-1.0, 1.0),
    "beta_cr": (-PI, PI),
    "gamma_cr": (-1.0, 1.0),
}

POINTS: tuple[str, ...] = (
    "UCAinF", "UCAinR", "UCAout", "LCAinF", "LCAinR", "LCAout",
    "UprightL", "UprightU", "UprightS", "Rodin", "Rodout",
)

#: A loop closes when its gap is at most this (units); it bounds the residual too.
CLOSE_TOL = 1e-11
#: A closed loop is at a toggle (two links in line, double root) when the length it
#: must reach is within this of its shortest or longest reach (units).
TOGGLE_TOL = 1e-9
#: A length below this is treated as zero (units).
LENGTH_TOL = 1e-12
#: Euler angles are at gimbal lock when |cos(middle angle)| is below this.
GIMBAL_TOL = 1e-9
#: Tolerance on the domain bounds (rad), so a solution on a bound is not lost to round-off.
DOMAIN_TOL = 1e-12


# --------------------------------------------------------------------------------------
# Frames (section 3.2.2-3.2.3, 3.4.4)
# --------------------------------------------------------------------------------------


def _stack3(x: ArrayLike, y: ArrayLike, z: ArrayLike) -> Array:
    x, y, z = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (x, y, z)))
    return np.stack([x, y, z], axis=-1)


def ACUCA(alpha, beta, gamma, tx, ty, tz) -> Array:
    """Upper control arm frame -> chassis: ``H(rot3DZXY(alpha, beta, gamma), t)``."""
    return homogeneous(rot3DZXY(alpha, beta, gamma), _stack3(tx, ty, tz))


def ACLCA(alpha, beta, gamma, tx, ty, tz) -> Array:
    """Lower control arm frame -> chassis: ``H(rot3D(alpha, beta, gamma), t)`` (ZYX)."""
    return homogeneous(rot3D(alpha, beta, gamma), _stack3(tx, ty, tz))


def AUCUpright(alpha, beta, gamma, tx, ty, tz) -> Array:
    """Upright frame -> upper arm frame: ``H(rot3DZXY(alpha, beta, gamma), t)``."""
    return homogeneous(rot3DZXY(alpha, beta, gamma), _stack3(tx, ty, tz))


def ALCUpright(alpha, beta, gamma, tx, ty, tz) -> Array:
    """Upright frame -> lower arm frame: ``H(rot3D(alpha, beta, gamma), t)`` (ZYX)."""
    return homogeneous(rot3D(alpha, beta, gamma), _stack3(tx, ty, tz))


def ACRod(beta, gamma, tx, ty, tz) -> Array:
    """Rod frame -> chassis: ``H(rot3D(0, beta, gamma), t)``, yaw and roll only."""
    return homogeneous(rot3D(0.0, beta, gamma), _stack3(tx, ty, tz))


def ACUpright(beta, alpha_u, beta_u, gamma_u, txu, tyu) -> Array:
    """Upright frame -> chassis: ``ACLCA(0, beta, 0, 0, 0, 0) . ALCUpright(au, bu, gu, txu, tyu, 0)``."""
    return ACLCA(0.0, beta, 0.0, 0.0, 0.0, 0.0) @ ALCUpright(alpha_u, beta_u, gamma_u, txu, tyu, 0.0)


# --------------------------------------------------------------------------------------
# Local points (section 3.3), as (..., 3) arrays in their component's frame
# --------------------------------------------------------------------------------------


def pUCAinF() -> Array:
    """Upper arm front inner pivot, the arm frame's origin."""
    return np.zeros(3)


def pUCAinR(yUCAinR) -> Array:
    """Upper arm rear inner pivot, on the hinge (local y)."""
    return _stack3(0.0, yUCAinR, 0.0)


def pUCAout(xUCAout, yUCAout) -> Array:
    """Upper arm outer joint."""
    return _stack3(xUCAout, yUCAout, 0.0)


def pLCAinF() -> Array:
    """Lower arm front inner pivot, the arm frame's origin."""
    return np.zeros(3)


def pLCAinR(yLCAinR) -> Array:
    """Lower arm rear inner pivot, on the hinge (local y)."""
    return _stack3(0.0, yLCAinR, 0.0)


def pLCAout(xLCAout, yLCAout) -> Array:
    """Lower arm outer joint."""
    return _stack3(xLCAout, yLCAout, 0.0)


def pUprightL() -> Array:
    """Upright base, the upright frame's origin."""
    return np.zeros(3)


def pUprightU(xUprightU) -> Array:
    """Upright upper joint, on the upright's x axis."""
    return _stack3(xUprightU, 0.0, 0.0)


def pUprightS(xUprightS, yUprightS, zUprightS=0.0) -> Array:
    """Upright side point, where the tie rod attaches."""
    return _stack3(xUprightS, yUprightS, zUprightS)


def pRodin() -> Array:
    """Tie rod inner end, the rod frame's origin."""
    return np.zeros(3)


def pRodout(xRodout) -> Array:
    """Tie rod outer end, on the rod's x axis."""
    return _stack3(xRodout, 0.0, 0.0)


# --------------------------------------------------------------------------------------
# Global points (section 3.4) and the constraint equations (section 4)
# --------------------------------------------------------------------------------------


def pUCAinFglobal(alpha, beta, gamma, tx, ty, tz) -> Array:
    return transform_points(ACUCA(alpha, beta, gamma, tx, ty, tz), pUCAinF())


def pUCAinRglobal(alpha, beta, gamma, tx, ty, tz, yUCAinR) -> Array:
    return transform_points(ACUCA(alpha, beta, gamma, tx, ty, tz), pUCAinR(yUCAinR))


def pUCAoutglobal(alpha, beta, gamma, tx, ty, tz, xUCAout, yUCAout) -> Array:
    return transform_points(ACUCA(alpha, beta, gamma, tx, ty, tz), pUCAout(xUCAout, yUCAout))


def pLCAinFglobal(alpha, beta, gamma, tx, ty, tz) -> Array:
    return transform_points(ACLCA(alpha, beta, gamma, tx, ty, tz), pLCAinF())


def pLCAinRglobal(alpha, beta, gamma, tx, ty, tz, yLCAinR) -> Array:
    return transform_points(ACLCA(alpha, beta, gamma, tx, ty, tz), pLCAinR(yLCAinR))


def pLCAoutglobal(alpha, beta, gamma, tx, ty, tz, xLCAout, yLCAout) -> Array:
    return transform_points(ACLCA(alpha, beta, gamma, tx, ty, tz), pLCAout(xLCAout, yLCAout))


def pUprightLglobal(beta, alpha_u, beta_u, gamma_u, txu, tyu) -> Array:
    return transform_points(ACUpright(beta, alpha_u, beta_u, gamma_u, txu, tyu), pUprightL())


def pUprightUglobal(beta, alpha_u, beta_u, gamma_u, txu, tyu, xUprightU) -> Array:
    return transform_points(ACUpright(beta, alpha_u, beta_u, gamma_u, txu, tyu), pUprightU(xUprightU))


def pUprightSglobal(beta, alpha_u, beta_u, gamma_u, txu, tyu, xUprightS, yUprightS, zUprightS=0.0) -> Array:
    return transform_points(ACUpright(beta, alpha_u, beta_u, gamma_u, txu, tyu),
                            pUprightS(xUprightS, yUprightS, zUprightS))


def pRodinGlobal(beta, gamma, tx, ty, tz) -> Array:
    return transform_points(ACRod(beta, gamma, tx, ty, tz), pRodin())


def pRodoutGlobal(beta, gamma, tx, ty, tz, xRodout) -> Array:
    return transform_points(ACRod(beta, gamma, tx, ty, tz), pRodout(xRodout))


def global_points(params: Mapping[str, ArrayLike], unknowns: Mapping[str, ArrayLike]) -> dict[str, Array]:
    """Every point of section 5.1 in the chassis frame, name -> ``(..., 3)`` (units).

    ``params`` holds the Table 2 names and ``unknowns`` the six solved angles; all
    broadcast together.  The lower arm uses ``ACLCA(0, beta, 0, 0, 0, 0)`` as in the paper.
    """
    p, u = params, unknowns
    uca = ACUCA(p["alpha_cuc"], u["beta_cuc"], p["gamma_cuc"], p["txcuc"], p["tycuc"], p["tzcuc"])
    lca = ACLCA(0.0, p["beta"], 0.0, 0.0, 0.0, 0.0)
    upright = ACUpright(p["beta"], u["alpha_lcu"], u["beta_lcu"], u["gamma_lcu"], p["txlcu"], p["tylcu"])
    rod = ACRod(u["beta_cr"], u["gamma_cr"], p["txcr"], p["tycr"], p["tzcr"])
    local = {
        "UCAinF": (uca, pUCAinF()),
        "UCAinR": (uca, pUCAinR(p["yUCAinR"])),
        "UCAout": (uca, pUCAout(p["xUCAout"], p["yUCAout"])),
        "LCAinF": (lca, pLCAinF()),
        "LCAinR": (lca, pLCAinR(p["yLCAinR"])),
        "LCAout": (lca, pLCAout(p["xLCAout"], p["yLCAout"])),
        "UprightL": (upright, pUprightL()),
        "UprightU": (upright, pUprightU(p["xUprightU"])),
        "UprightS": (upright, pUprightS(p["xUprightS"], p["yUprightS"], p["zUprightS"])),
        "Rodin": (rod, pRodin()),
        "Rodout": (rod, pRodout(p["xRodout"])),
    }
    return {name: transform_points(A, q) for name, (A, q) in local.items()}


def equationsU(params: Mapping[str, ArrayLike], unknowns: Mapping[str, ArrayLike]) -> Array:
    """``pUprightUglobal - pUCAoutglobal``, ``(..., 3)``: zero when the upper loop closes."""
    p, u = params, unknowns
    lhs = pUprightUglobal(p["beta"], u["alpha_lcu"], u["beta_lcu"], u["gamma_lcu"], p["txlcu"], p["tylcu"],
                          p["xUprightU"])
    rhs = pUCAoutglobal(p["alpha_cuc"], u["beta_cuc"], p["gamma_cuc"], p["txcuc"], p["tycuc"], p["tzcuc"],
                        p["xUCAout"], p["yUCAout"])
    return lhs - rhs


def equationsS(params: Mapping[str, ArrayLike], unknowns: Mapping[str, ArrayLike]) -> Array:
    """``pUprightSglobal - pRodoutGlobal``, ``(..., 3)``: zero when the tie-rod loop closes."""
    p, u = params, unknowns
    lhs = pUprightSglobal(p["beta"], u["alpha_lcu"], u["beta_lcu"], u["gamma_lcu"], p["txlcu"], p["tylcu"],
                          p["xUprightS"], p["yUprightS"], p["zUprightS"])
    rhs = pRodoutGlobal(u["beta_cr"], u["gamma_cr"], p["txcr"], p["tycr"], p["tzcr"], p["xRodout"])
    return lhs - rhs


def deqs(params: Mapping[str, ArrayLike], unknowns: Mapping[str, ArrayLike]) -> Array:
    """The six equations, ``Join[equationsU, equationsS]`` as residuals ``(..., 6)``."""
    return np.concatenate([equationsU(params, unknowns), equationsS(params, unknowns)], axis=-1)


def in_domain(unknowns: Mapping[str, ArrayLike], tol: float = DOMAIN_TOL) -> NDArray[np.bool_]:
    """True where every unknown lies in the paper's ``cons`` (closed, with ``tol`` rad)."""
    ok = True
    for name, (lo, hi) in DOMAIN.items():
        v = np.asarray(unknowns[name], dtype=np.float64)
        ok = ok & (v >= lo - tol) & (v <= hi + tol)
    return np.asarray(ok)


# --------------------------------------------------------------------------------------
# Parameter handling
# --------------------------------------------------------------------------------------


def resolve_params(params: Mapping[str, ArrayLike] | None = None, **overrides: ArrayLike) -> dict:
    """Table 2 baseline, updated by ``params`` then ``overrides``; validated.

    Returns name -> float when every value is a scalar, else name -> array, all of one
    broadcast shape.  Raises ``ValueError`` naming an unknown parameter, a non-finite or
    non-numeric value, or shapes that do not broadcast.
    """
    merged: dict[str, object] = dict(BASELINE)
    for source in (params or {}, overrides):
        for name, value in source.items():
            if name not in PARAMETER_BY_NAME:
                raise ValueError(f"unknown parameter {name!r}; the Table 2 names are: {', '.join(PARAMETER_NAMES)}")
            merged[name] = value
    scalars: dict[str, float] = {}
    arrays: dict[str, Array] = {}
    for name, value in merged.items():
        if type(value) is float or type(value) is int:  # the common case, kept fast
            if not math.isfinite(value):
                raise ValueError(f"parameter {name!r} must be finite, got {value!r}")
            scalars[name] = float(value)
            continue
        a = as_finite(value, f"parameter {name!r}")
        if a.ndim == 0:
            scalars[name] = float(a)
        else:
            arrays[name] = a
    if not arrays:
        return scalars
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrays.values()))
    except ValueError:
        shapes = {n: a.shape for n, a in arrays.items()}
        raise ValueError(f"parameter arrays do not broadcast together: {shapes}") from None
    out = {n: np.broadcast_to(v, shape) for n, v in scalars.items()}  # read-only views, no copies
    out.update({n: np.broadcast_to(a, shape) for n, a in arrays.items()})
    return {n: out[n] for n in PARAMETER_NAMES}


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


# --------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Assembly:
    """One solution of the six equations: the unknowns (rad), global points, residual."""

    unknowns: dict[str, float]
    points: dict[str, Array]
    residual: float
    in_domain: bool
    toggle: bool
    gimbal: bool


RULE_CONTINUITY = "continuity"
RULE_NEUTRAL = "neutral"
CHOICE_RULES = {
    RULE_CONTINUITY: "closest (Euclidean distance of the six angles) to the previous solution",
    RULE_NEUTRAL: "closest (Euclidean distance of the six angles) to the paper's all-zero neutral configuration",
}


def _points_array(pts: Mapping[str, V.Vec]) -> dict[str, Array]:
    """Points of one pose (Python-float components) as arrays ``(3,)``."""
    return {n: np.array(v) for n, v in pts.items()}


def _candidates(k: dict) -> tuple[Array, NDArray[np.bool_]]:
    """A kernel's candidates as arrays: unknowns ``S + (16, 6)`` and in-domain solutions ``S + (16,)``."""
    stack = k["ops"].stack
    cands = np.moveaxis(np.array([stack(c) for c in k["cands"]], dtype=np.float64), (0, 1), (-2, -1))
    return cands, np.moveaxis(stack(k["closes"]) & stack(k["inside"]), 0, -1)


@dataclass(frozen=True, eq=False)
class PaperSolution(StatusMixin):
    """What :func:`solve_paper` returns, for scalar parameters or arrays of shape ``S``.

    Attributes
    ----------
    params : dict, the resolved Table 2 parameters (floats, or arrays of shape ``S``).
    status_code : 0 ok, 1 infeasible, 2 singular, per element (see ``status``).
    unknowns : dict name -> float or array ``S`` (rad), the chosen solution; NaN where none.
    points : dict name -> array ``S + (3,)`` (paper axes, units); NaN where none.
    residual : float or array ``S``: max |equation| at the chosen solution (units).
    n_solutions : int or array ``S``: the number of solutions inside the domain.
    angles_unique : False where the chosen angles are at gimbal lock (pose exact, angles
        one valid choice among infinitely many).
    rule : ``"continuity"`` or ``"neutral"``, how the solution was chosen (``CHOICE_RULES``).
    """

    params: dict
    status_code: object
    unknowns: dict
    points: dict[str, Array]
    residual: object
    n_solutions: object
    angles_unique: object
    rule: str
    _ref: tuple = field(repr=False)
    _given_kernel: dict | None = field(repr=False)
    _chosen: object = field(repr=False)
    _chosen_points: dict | None = field(default=None, repr=False)

    @cached_property
    def _kernel(self) -> dict:
        """Every candidate, none pruned (recomputed when the solve pruned or kept none)."""
        if self._given_kernel is not None and not self._given_kernel["pruned"]:
            return self._given_kernel
        return _kernel(V.ARRAY if self.shape else V.SCALAR, self.params, self._ref)

    @property
    def all_unknowns(self) -> Array:
        """Every candidate ``S + (16, 6)`` (rad), shifted by 2 pi k towards the domain."""
        return self._candidate_arrays[0]

    @property
    def valid(self) -> NDArray[np.bool_]:
        """``S + (16,)``: which candidates are solutions inside the domain."""
        return self._candidate_arrays[1]

    @cached_property
    def _candidate_arrays(self) -> tuple[Array, NDArray[np.bool_]]:
        return _candidates(self._kernel)

    @cached_property
    def closes(self) -> NDArray[np.bool_]:
        """``S + (16,)``: which candidates close both loops, inside the domain or not."""
        return np.moveaxis(self._kernel["ops"].stack(self._kernel["closes"]), 0, -1)

    @cached_property
    def diagnostics(self) -> dict[str, Array]:
        """Per loop: ``gap_*`` (units it misses by), ``margin_*`` (units to a toggle),
        ``free_*`` (every angle closes it), ``short_*`` (link too short); ``_S`` ones
        are ``S + (2,)`` over the two upper-loop roots."""
        k = self._kernel
        out = {}
        for f in ("gap", "margin", "free", "short"):
            out[f + "_U"] = np.asarray(getattr(k["loop_U"], f))
            out[f + "_S"] = np.moveaxis(k["ops"].stack([getattr(l, f) for l in k["loops_S"]]), 0, -1)
        out["has_arm"] = np.asarray(k["has_arm"])
        return out

    @property
    def message(self):
        """A sentence a student understands: a str, or a list of str per element."""
        if self.shape == ():
            return _message(self, ())
        return [_message(self, i) for i in np.ndindex(self.shape)]

    def _require_scalar(self, what: str) -> None:
        if self.shape != ():
            raise ValueError(f"{what} is for a single parameter set; this result holds shape {self.shape} "
                             "(use all_unknowns, valid and n_solutions)")

    @cached_property
    def solutions(self) -> tuple[Assembly, ...]:
        """Every solution inside the domain (scalar input), in enumeration order."""
        self._require_scalar("solutions")
        k = self._given_kernel or self._kernel  # pruning keeps every in-domain candidate
        return tuple(self._assembly(i, True, k) for i, (c, inside) in enumerate(zip(k["closes"], k["inside"]))
                     if c and inside)

    @property
    def chosen_index(self) -> int | None:
        """Position of the chosen solution in ``solutions`` (scalar input); None if none."""
        self._require_scalar("chosen_index")
        if not self.n_solutions:
            return None
        return int(np.count_nonzero(self.valid[: int(self._chosen)]))

    def outside(self) -> tuple[Assembly, ...]:
        """Assemblies that close both loops but have no representation inside ``cons``.

        One per pose, with principal angles in ``(-pi, pi]`` (scalar input).
        """
        self._require_scalar("outside")
        closes = self.closes.reshape(4, 4)
        poses = closes.any(axis=1) & ~self.valid.reshape(4, 4).any(axis=1)
        return tuple(self._assembly(int(q * 4 + np.argmax(closes[q])), False) for q in np.flatnonzero(poses))

    def display(self) -> "Display":
        """What to draw for this (scalar) result, as the paper's Figure 3 does.

        The chosen solution when the linkage assembles; otherwise an assembly that closes
        both loops outside the domain if there is one, else the pose of nearest approach
        (each arm turned to where it comes closest), whose unclosed joints are listed in
        ``broken`` as pairs of point names with the gap between them.
        """
        self._require_scalar("display")
        if self.n_solutions:
            return Display(self.points, ())
        closes = self.closes
        if closes.any():
            return Display(self._assembly(int(np.argmax(closes)), False).points, ())
        d = self.diagnostics
        iu = 0 if d["gap_U"] > CLOSE_TOL else _upper_root(self.all_unknowns, d["gap_S"])[0]
        unknowns = {n: float(v) for n, v in zip(UNKNOWNS, _principal(self.all_unknowns[iu * 8]))}
        pts = _points_array(_forward(V.SCALAR, self.params, unknowns))
        broken = tuple((a, b, float(np.linalg.norm(pts[a] - pts[b])))
                       for a, b in (("UCAout", "UprightU"), ("Rodout", "UprightS"))
                       if np.linalg.norm(pts[a] - pts[b]) > CLOSE_TOL)
        return Display(pts, broken)

    def _assembly(self, k: int, inside: bool, kern: dict | None = None) -> Assembly:
        """Candidate ``k`` of a scalar result as an :class:`Assembly` (principal angles if outside)."""
        kern = kern or self._kernel
        values = kern["cands"][k] if inside else (float(_principal(v)) for v in kern["cands"][k])
        unknowns = dict(zip(UNKNOWNS, values))
        # the chosen solution's points were computed by the solve already
        pts = self._chosen_points if inside and k == self._chosen else _forward(V.SCALAR, self.params, unknowns)
        toggle = kern["loop_U"].margin <= TOGGLE_TOL or kern["loops_S"][k // 8].margin <= TOGGLE_TOL
        return Assembly(unknowns, _points_array(pts), _residual(V.SCALAR, pts), inside, bool(toggle),
                        bool(kern["gimbals"][k // 4]))


@dataclass(frozen=True)
class Display:
    """Points to draw (name -> (3,)) and the joints left open: ``(point, point, gap)``."""

    points: dict[str, Array]
    broken: tuple[tuple[str, str, float], ...]


def _principal(angle):
    """Shift angles into ``(-pi, pi]``."""
    return PI - (PI - np.asarray(angle)) % TWO_PI


def _message(r: PaperSolution, i: tuple) -> str:
    p = {k: float(np.asarray(v)[i]) for k, v in r.params.items()}
    code = int(np.asarray(r.status_code)[i])
    d = {k: v[i] for k, v in r.diagnostics.items()} if code != STATUS_OK else {}
    if code != STATUS_INFEASIBLE:
        n = int(np.asarray(r.n_solutions)[i])
        text = (f"Assembles: {n} solution{'s' if n != 1 else ''} inside the paper's angle domain; "
                f"showing the one {CHOICE_RULES[r.rule]}.")
        if code == STATUS_SINGULAR:
            text = "Singular: " + _singular_reason(d, p) + " " + text
        if not bool(np.asarray(r.angles_unique)[i]):
            text += (" Note: these Euler angles are at gimbal lock (middle angle at ±90°): the pose is exact, "
                     "but the angles are one valid choice among infinitely many.")
        return text
    if d["gap_U"] > CLOSE_TOL:
        which = "too short" if d["short_U"] else "too long"
        return (f"Infeasible: the upper loop (upper arm to upright) cannot close. The upright "
                f"(|xUprightU| = {abs(p['xUprightU']):.3g}) is {which} to reach the upper arm's outer joint "
                f"at any upper arm angle; it misses by {d['gap_U']:.3g} units.")
    cands = r.all_unknowns[i]
    j, any_in = _upper_root(cands, d["gap_S"])
    if not any_in:
        lo, hi = DOMAIN["beta_cuc"]
        vals = " and ".join(f"{v:.3f}" for v in np.unique(np.round(_principal(cands[::8, 0]), 9)))
        return (f"Infeasible: the upper loop closes only at beta_cuc = {vals} rad, outside the paper's domain "
                f"{lo} <= beta_cuc <= {hi}.")
    gaps = d["gap_S"]
    if gaps[j] > CLOSE_TOL:
        which = "too short" if d["short_S"][j] else "too long"
        return (f"Infeasible: the tie-rod loop (tie rod to upright) cannot close. The tie rod "
                f"(|xRodout| = {abs(p['xRodout']):.3g}) is {which} to reach the upright's steering point "
                f"UprightS, however the upright turns about its axis; it misses by {gaps[j]:.3g} units.")
    return ("Infeasible: both loops close, but only with angles outside the paper's domain: "
            + _domain_violation(cands, r.closes[i]) + ".")


def _upper_root(cands: Array, gap_S: Array) -> tuple[int, bool]:
    """The upper-loop root to blame the tie-rod loop on: the in-domain ``beta_cuc`` root
    with the smaller tie-rod gap (any root if neither is in the domain), and whether
    one is in the domain.  ``cands`` is one element's ``(16, 6)``."""
    lo, hi = DOMAIN["beta_cuc"]
    roots = cands[::8, 0]
    u_in = (roots >= lo - DOMAIN_TOL) & (roots <= hi + DOMAIN_TOL)
    return int(np.argmin(np.where(u_in, gap_S, np.inf) if u_in.any() else gap_S)), bool(u_in.any())


def _domain_violation(cands: Array, closes: NDArray[np.bool_]) -> str:
    """Name the bounds broken by the closing candidate nearest to the domain."""
    lows = np.array([DOMAIN[n][0] for n in UNKNOWNS])
    highs = np.array([DOMAIN[n][1] for n in UNKNOWNS])
    values = np.where(np.isin(np.arange(6), [UNKNOWNS.index(n) for n in _FULL_TURN]), cands, _principal(cands))
    excess = np.maximum(values - highs, 0.0) + np.maximum(lows - values, 0.0)
    k = int(np.argmin(np.where(closes, excess.sum(axis=-1), np.inf)))
    return "; ".join(f"{UNKNOWNS[j]} = {values[k, j]:.3f} rad is outside [{lows[j]:.3g}, {highs[j]:.3g}]"
                     for j in np.flatnonzero(excess[k] > DOMAIN_TOL))


def _singular_reason(d: Mapping, p: Mapping[str, float]) -> str:
    if abs(p["xUprightU"]) <= LENGTH_TOL:
        return "xUprightU = 0, so the upright has no length and its orientation is undetermined."
    if d["free_U"]:
        return ("the upper arm's outer joint stays at the same distance from the upright's base all round its "
                "circle, so every beta_cuc closes the upper loop (one is shown).")
    if not d["has_arm"]:
        return ("the tie-rod point UprightS lies on the upright's own axis (yUprightS = zUprightS = 0), so the "
                "tie rod cannot fix the upright's rotation about that axis (one is shown).")
    if np.any(d["free_S"]):
        return ("UprightS stays at the same distance from the tie rod's inner joint however the upright turns, "
                "so its rotation about its axis is undetermined (one is shown).")
    if d["margin_U"] <= TOGGLE_TOL:
        return ("the upper loop is at a toggle: the upright is at the limit of its reach, where the two upper-arm "
                "angles that close the loop merge into one.")
    return ("the tie-rod loop is at a toggle: the tie rod is at the limit of its reach, where the two ways the "
            "upright can turn to meet it merge into one.")


def solve_paper(params: Mapping[str, ArrayLike] | None = None, *, previous: ArrayLike | Mapping | None = None,
                **overrides: ArrayLike) -> PaperSolution:
    """Solve the paper's six constraint equations exactly, inside the domain ``cons``.

    Parameters
    ----------
    params : mapping of Table 2 names to values, optional
        Starts from the Table 2 baseline; ``params`` then ``overrides`` replace values.
        Any value may be an array; all broadcast together to one shape ``S``.
    previous : mapping of the six unknowns, or array ``(..., 6)`` in ``UNKNOWNS`` order
        A previous solution (a slider being dragged, a sweep): the in-domain solution
        closest to it is chosen (rule ``"continuity"``).  Without it the one closest to
        the paper's all-zero neutral angles is chosen (rule ``"neutral"``).  Equal
        distances go to the first candidate in enumeration order.
    **overrides : Table 2 names with scalar or array values.

    Returns
    -------
    PaperSolution
        ``status`` (ok / infeasible / singular), ``unknowns``, ``points``,
        ``solutions`` (every in-domain assembly, scalar input), ``residual``, ``message``.

    Raises
    ------
    ValueError
        An unknown parameter name, a non-finite value, shapes that do not broadcast, or a
        malformed ``previous``.
    """
    p = resolve_params(params, **overrides)
    rule = RULE_NEUTRAL if previous is None else RULE_CONTINUITY
    if not isinstance(p["beta"], np.ndarray):
        ref = _reference(previous, V.SCALAR)
        kernel = _kernel(V.SCALAR, p, ref, prune=True)
        out = _choose(V.SCALAR, p, kernel)
        chosen_points = out.pop("points")
        points = _points_array(chosen_points)
    else:
        shape = p["beta"].shape
        given = _reference(previous, V.ARRAY)
        try:
            ref = tuple(np.broadcast_to(r, shape) for r in given)
        except ValueError:
            raise ValueError(f"previous must broadcast to the parameters' shape {shape} (with a last axis of 6), "
                             f"got shape {np.shape(previous) if not isinstance(previous, Mapping) else 'a mapping'}"
                             ) from None
        kernel = chosen_points = None  # recomputed on request: a million elements' candidates are large
        out, points = _solve_chunks(p, ref, shape)
    return PaperSolution(
        params=p, status_code=out["status"], unknowns=out["unknowns"], points=points,
        residual=out["residual"], n_solutions=out["n_solutions"], angles_unique=out["angles_unique"],
        rule=rule, _ref=ref, _given_kernel=kernel, _chosen=out["chosen"], _chosen_points=chosen_points,
    )


#: Threads that solve blocks in parallel in array mode (one per core).
WORKERS = os.cpu_count() or 1
#: Elements solved per block in array mode: blocks that stay in cache run ~10x faster
#: than whole million-element arrays (32768 measured best here, with two threads).
CHUNK = 32768


def _solve_chunks(p: Mapping[str, Array], ref: tuple, shape: tuple) -> tuple[dict, dict]:
    size = int(np.prod(shape))
    flat = {n: a.reshape(-1) for n, a in p.items()}
    flat_ref = tuple(r.reshape(-1) for r in ref)
    out = {"status": np.empty(size, np.int8), "n_solutions": np.empty(size, np.int64),
           "chosen": np.empty(size, np.int64), "residual": np.empty(size),
           "angles_unique": np.empty(size, bool), "unknowns": {n: np.empty(size) for n in UNKNOWNS}}
    points = {n: np.empty((3, size)) for n in POINTS}

    def solve_block(lo: int) -> None:  # writes only its own slice of the outputs
        sl = slice(lo, min(lo + CHUNK, size))
        pc = {n: a[sl] for n, a in flat.items()}
        block = _choose(V.ARRAY, pc, _kernel(V.ARRAY, pc, tuple(r[sl] for r in flat_ref)))
        for key in ("status", "n_solutions", "chosen", "residual", "angles_unique"):
            out[key][sl] = block[key]
        for n in UNKNOWNS:
            out["unknowns"][n][sl] = block["unknowns"][n]
        for n, v in block["points"].items():
            for j in range(3):
                points[n][j, sl] = v[j]

    starts = range(0, size, CHUNK)
    if len(starts) > 1 and WORKERS > 1:  # numpy's ufuncs release the GIL: blocks run on every core
        with ThreadPoolExecutor(max_workers=WORKERS) as pool:
            list(pool.map(solve_block, starts))
    else:
        for lo in starts:
            solve_block(lo)
    for key in ("status", "n_solutions", "chosen", "residual", "angles_unique"):
        out[key] = out[key].reshape(shape)
    out["unknowns"] = {n: v.reshape(shape) for n, v in out["unknowns"].items()}
    return out, {n: v.T.reshape(shape + (3,)) for n, v in points.items()}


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


def _reference(previous, o) -> tuple:
    """The six reference angles for the choice: ``previous``, or zeros."""
    if previous is None:
        return (0.0,) * 6
    if isinstance(previous, Mapping):
        missing = [n for n in UNKNOWNS if n not in previous]
        if missing:
            raise ValueError(f"previous must name all six unknowns; missing {missing}")
        values = [previous[n] for n in UNKNOWNS]
    else:
        arr = np.asarray(previous, dtype=np.float64)
        if arr.shape[-1:] != (6,):
            raise ValueError(f"previous must have shape (..., 6) in the order {UNKNOWNS}, got shape {arr.shape}")
        values = [arr[..., j] for j in range(6)]
    out = []
    for v in values:
        a = np.asarray(v, dtype=np.float64)
        a = np.where(np.isfinite(a), a, 0.0)  # a previous failure carries no preference
        out.append(float(a) if (a.ndim == 0 and not o.is_array) else a)
    return tuple(out)


def track_paper(beta: ArrayLike, params: Mapping[str, ArrayLike] | None = None, *,
                previous: ArrayLike | Mapping | None = None, **overrides) -> tuple[Array, NDArray[np.int64]]:
    """Follow one branch over a 1-D sequence of ``beta``: unknowns ``(N, 6)``, counts ``(N,)``.

    Every point is enumerated in one vectorised call; then each point takes the in-domain
    solution closest to the one before (the first: closest to ``previous``, else to the
    neutral zero angles).  A point with no solution (NaN row) passes on the last solution
    found, so the branch is picked up again where the linkage re-assembles.
    """
    values = np.asarray(beta, dtype=np.float64)
    if values.ndim != 1:
        raise ValueError(f"beta must be a 1-D sequence of angles, got shape {values.shape}")
    merged = dict(params or {}, **overrides)
    merged.pop("beta", None)
    cands, valid = _candidates(_kernel(V.ARRAY, resolve_params(merged, beta=values), (0.0,) * 6))
    ref = np.asarray(_reference(previous, V.ARRAY), dtype=np.float64) if previous is not None else np.zeros(6)
    out = np.full((values.size, 6), np.nan)
    for k in range(values.size):
        if valid[k].any():
            options = cands[k][valid[k]]
            out[k] = ref = options[np.argmin(np.sum((options - ref) ** 2, axis=1))]
    return out, np.count_nonzero(valid, axis=-1)


def sweep_paper(beta: ArrayLike, params: Mapping[str, ArrayLike] | None = None, *,
                previous: ArrayLike | Mapping | None = None, **overrides) -> list[PaperSolution]:
    """One scalar :class:`PaperSolution` per ``beta``, on the branch :func:`track_paper` follows."""
    tracked, _ = track_paper(beta, params, previous=previous, **overrides)
    merged = dict(params or {}, **overrides)
    merged.pop("beta", None)
    return [solve_paper(merged, beta=float(b), previous=None if np.isnan(row[0]) else row)
            for b, row in zip(np.asarray(beta, dtype=np.float64), tracked)]
