"""Beyond a corner's reach: for the message of a travel target the reach does not contain.

:func:`beyond` tells whether the design's branch meets the target at this rack outside
the reach (:mod:`dws_nb.corner.reach`), about where, and what lies between: the span where
the linkage stops assembling and which loop does not close there, or none (the travel turns
back first).  Sampled and bisected, not exact: it words a message, the reach stays exact.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .. import _ops as V
from .kinematics import CLOSE_TOL_MM, _TIE, _UPPER, _kinematics
from .reach import MAX_LCA_ANGLE_RAD, reach_at

if TYPE_CHECKING:
    from .model import _Model

Array = NDArray[np.float64]

#: Samples of the design's branch over [-MAX_LCA_ANGLE_RAD, MAX_LCA_ANGLE_RAD] at a rack,
#: to tell whether it meets a target beyond the reach (messages only).
SCAN_POINTS = 4001
#: Bisection steps on an edge of a span where the linkage does not assemble (messages only).
EDGE_STEPS = 50


def _scan(m: _Model, rack: float) -> tuple[Array, Array, Array]:
    """The design's branch at this rack, sampled (cached with the rack's reach): angles,
    whether the linkage assembles, travels."""
    row = reach_at(m, rack)
    if "scan" not in row:
        th = np.linspace(-MAX_LCA_ANGLE_RAD, MAX_LCA_ANGLE_RAD, SCAN_POINTS)
        th[SCAN_POINTS // 2] = 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            k = _kinematics(V.ARRAY, m, th, np.full(th.size, rack))
        row["scan"] = (th, k["feasible"], k["W"][2] - m.W0[2])
    return row["scan"]


def _edge(m: _Model, rack: float, good: float, bad: float) -> float:
    """Where the linkage stops assembling between ``good`` (assembles) and ``bad`` (does not)."""
    for _ in range(EDGE_STEPS):
        mid = 0.5 * (good + bad)
        if _kinematics(V.SCALAR, m, mid, rack)["feasible"]:
            good = mid
        else:
            bad = mid
    return good


def beyond(m: _Model, rack: float, travel: float) -> dict | None:
    """Whether the design's branch meets ``travel`` at this rack outside the reach: None, or
    ``theta`` (about where, rad), ``end`` (the end of the reach on its side, rad), and what
    lies between the reach and it: ``gap`` (the
    angles where the linkage stops and starts assembling again, NaN for the second where the
    span is narrower than the samples, and the loop that does not close there) or None (at
    the samples between, the linkage assembles: the travel turns back first)."""
    row = reach_at(m, rack)
    th, feas, tr = _scan(m, rack)
    lo, hi = row["theta_lo"], row["theta_hi"]
    both = feas[:-1] & feas[1:]
    with np.errstate(invalid="ignore"):
        cross = both & ((tr[:-1] - travel) * (tr[1:] - travel) <= 0.0)
    outside = (th[1:] > hi) | (th[:-1] < lo) if not row["empty"] else np.ones(th.size - 1, bool)
    cells = np.flatnonzero(cross & outside)
    if not cells.size:
        return None
    j = cells[np.argmin(np.abs(th[cells]))]
    t0, t1 = tr[j], tr[j + 1]
    theta = float(th[j] + (th[j + 1] - th[j]) * ((travel - t0) / (t1 - t0) if t1 != t0 else 0.0))
    start, kind = (hi, row["kind_hi"]) if theta > 0 else (lo, row["kind_lo"])
    span = (th > min(start, theta)) & (th < max(start, theta))
    off = np.flatnonzero(span & ~feas)
    if not off.size:
        if kind in (_UPPER, _TIE) and not row["empty"]:  # a loop toggles there: a gap narrower than the samples
            return {"theta": theta, "end": float(start), "gap": (float(start), math.nan, int(kind))}
        return {"theta": theta, "end": float(start), "gap": None}
    # the first span where the linkage does not assemble, outwards from the reach: its edges
    step = 1 if theta > 0 else -1
    i0 = off[0] if theta > 0 else off[-1]
    i = i0
    while not feas[i + step]:  # the sample nearest theta assembles, so this stops before it
        i += step
    a = _edge(m, rack, float(th[i0 - step]), float(th[i0])) if feas[i0 - step] else float(th[i0])
    b = _edge(m, rack, float(th[i + step]), float(th[i]))
    k = _kinematics(V.SCALAR, m, 0.5 * (a + b), rack)
    loop = _UPPER if k["gap_u"] > CLOSE_TOL_MM else _TIE
    return {"theta": theta, "end": float(start), "gap": (min(a, b), max(a, b), loop)}
