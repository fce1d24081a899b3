"""The hardpoint corner, prepared for solving: circles, branch signs, upright-local
coordinates, the upper loop's interval, the cache of reaches per rack (:mod:`.reach`), and
the solver's named tolerances.

See :mod:`dws_nb.corner.solve` for the method."""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import weakref
from typing import TYPE_CHECKING, Mapping

import numpy as np
from numpy.typing import NDArray

from .. import _ops as V
from .kinematics import _kinematics
from .reach import reach_at, upper_run

if TYPE_CHECKING:
    from .design import Design

Array = NDArray[np.float64]


#: The travel target is met to this (mm): |W_z - W_z,design - travel_mm| <= it.
TRAVEL_TOL_MM = 1e-9
#: A travel root met to this (mm) after one Newton step from its starting guess is kept as
#: it is (else it is iterated on and polished).
UNPOLISHED_TOL_MM = 5e-11
#: Near a toggle the travel goes like the square root of the lower arm's distance to it,
#: so steeply that neighbouring floats of the angle may differ by more than TRAVEL_TOL_MM
#: in travel; there (the root's bracket closed to a few floats) the target is met to this (mm).
STEEP_TRAVEL_TOL_MM = 1e-6
#: A closed loop is at a toggle (status ``singular``) when the length it must reach is
#: within this of its shortest or longest reach (mm).
TOGGLE_TOL_MM = 1e-6
#: The wheel centre's vertical velocity (mm per rad of the lower arm) below which the
#: travel is at an extremum and cannot drive the linkage.
MIN_TRAVEL_RATE_MM_PER_RAD = 1e-9
#: The travel root's iteration (Newton, bisection where a step leaves the bracket) stops
#: after this many steps (never reached in practice: a few suffice from the reach's
#: samples, and bisection halves a cell to round-off in ~50).
MAX_STEPS = 100
#: A design must move at least this far (rad of the lower arm) about the design position at
#: rack 0 before a loop toggles or the travel turns back.
MIN_RUN_RAD = 2.0 * math.pi / 2400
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
    upper: tuple = ()  # the upper loop's interval about the design angle (reach.upper_run)
    reaches: dict = field(default_factory=dict)  # rack (mm) -> its reach (reach.reach), filled on use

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
    m = _Model(**args, upper=upper_run(m))
    r0 = reach_at(m, 0.0)
    if not r0["theta_hi"] - r0["theta_lo"] >= MIN_RUN_RAD:
        raise ValueError(f"invalid design: the linkage moves less than {MIN_RUN_RAD:.2g} rad of the lower arm about "
                         "the design position before a loop toggles or the travel turns back")
    return m
