"""The seed paper's double wishbone model, faithfully: Table 2, frames, points, equations.

Everything here keeps the paper's names (sections 3.2-3.4, 4, 5.1, 6 and Table 2) and
its frame: x lateral (outboard), y longitudinal, z up, lengths in unit-less "units",
angles in radians (see CONVENTIONS.md).  The frames map each component's local frame
into the chassis frame (``local2chassis``), acting on points ``(..., 3)``; the paper's
homogeneous ``[x, y, z, 1]`` is implicit in :func:`dws_nb.geometry.transform_points`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geometry import (
    MAX_MAGNITUDE,
    MIN_MAGNITUDE,
    as_finite,
    broadcast_shape,
    short_repr,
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

    Every value passes :func:`dws_nb.geometry.as_finite` (real numbers only, finite, within
    ``MAX_MAGNITUDE``), and the broadcast shape is checked against ``MAX_ELEMENTS`` and
    ``MAX_NDIM`` before anything of it is allocated.  Returns name -> float when every
    value is a scalar, else name -> array, all of one broadcast shape.  Raises
    ``TypeError`` if ``params`` is not a mapping, ``ValueError`` naming an unknown
    parameter, a refused value, or shapes that do not broadcast.
    """
    # params then overrides, each name where it first appears (the order of the checks below)
    given = overrides if params is None else {**_mapping(params, "params"), **overrides}
    for name in given:
        if name not in PARAMETER_BY_NAME:
            raise ValueError(f"unknown parameter {name!r}; the Table 2 names are: {', '.join(PARAMETER_NAMES)}")
    scalars: dict[str, float] = dict(BASELINE)  # in Table 2 order
    arrays: dict[str, Array] = {}
    low, high = MIN_MAGNITUDE, MAX_MAGNITUDE
    # checked in Table 2 order, so that of two refused values the first in the table is named
    for name in (given if len(given) < 2 else [n for n in PARAMETER_NAMES if n in given]):
        value = given[name]
        # the common case, kept fast: a plain float or int the door would accept as it is
        if (type(value) is float or type(value) is int) and (low <= value <= high or -high <= value <= -low
                                                              or value == 0):
            scalars[name] = float(value)
            continue
        a = as_finite(value, f"parameter {name!r}")
        if a.ndim == 0:
            scalars[name] = float(a)
        else:
            del scalars[name]
            arrays[name] = a
    if not arrays:
        return scalars
    shape = broadcast_shape({f"parameter {n!r}": a.shape for n, a in arrays.items()})
    out = {n: np.broadcast_to(v, shape) for n, v in scalars.items()}  # read-only views, no copies
    out.update({n: np.broadcast_to(a, shape) for n, a in arrays.items()})
    return {n: out[n] for n in PARAMETER_NAMES}


def _mapping(params: object, label: str) -> Mapping:
    """``params`` itself if it is a mapping (None: an empty one), else ``TypeError`` naming ``label``."""
    if params is None:
        return {}
    if not isinstance(params, Mapping):
        raise TypeError(f"{label} must be a mapping of Table 2 names to values (a dict) or None, got "
                        f"{type(params).__name__} {short_repr(params)}")
    return params
