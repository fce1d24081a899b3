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
    samples: dict = field(default_factory=dict)  # the reach's rack-independent samples (reach._side_samples)
    # and its "poses" memo of one-by-one poses (reach._scalar_pose), filled on use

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


def _over(v: V.Vec, n: float) -> V.Vec:
    """``v / n`` component by component (exact where ``v`` lies along an axis: a unit
    vector along x stays (1, 0, 0), so a pivot moved along its own axis changes nothing)."""
    return (v[0] / n, v[1] / n, v[2] / n)


def _direction(v: V.Vec) -> V.Vec:
    return _over(v, V.norm(V.SCALAR, v))


def _circle(front: V.Vec, rear: V.Vec, outer: V.Vec):
    """An arm's circle: centre, unit radial direction at the design, e2 = k x e1, unit axis k, radius."""
    k = _direction(V.sub(rear, front))
    c = V.axpy(V.dot(V.sub(outer, front), k), k, front)
    r = V.norm(V.SCALAR, V.sub(outer, c))
    e1 = _over(V.sub(outer, c), r)
    return c, e1, V.cross(k, e1), k, r


def _prepare(d: Design) -> _Model:
    """The model of ``d``, in Python floats (3-vectors as tuples: a few hundred operations)."""
    o = V.SCALAR
    P = {n: _t(getattr(d, n)) for n in ("uca_front", "uca_rear", "uca_outer", "lca_front", "lca_rear", "lca_outer",
                                        "tie_inner", "tie_outer", "wheel_center", "spindle_point")}
    c_l, e1_l, e2_l, k_l, r_l = _circle(P["lca_front"], P["lca_rear"], P["lca_outer"])
    c_u, e1_u, e2_u, k_u, r_u = _circle(P["uca_front"], P["uca_rear"], P["uca_outer"])
    L0, U0, T0 = P["lca_outer"], P["uca_outer"], P["tie_outer"]
    e0 = _direction(V.sub(U0, L0))
    q = V.sub(T0, L0)
    t_ax = V.dot(q, e0)
    qr = V.axpy(-t_ax, e0, q)
    rho_t = V.norm(o, qr)
    g0 = _over(qr, rho_t)
    h0 = V.cross(e0, g0)
    to_local = lambda v: (V.dot(e0, v), V.dot(g0, v), V.dot(h0, v))  # noqa: E731  the frame (e, g, h) at L
    a0 = _t(d.spin_axis)
    local = {"W": to_local(V.sub(P["wheel_center"], L0)), "S": to_local(V.sub(P["spindle_point"], L0)),
             "a": to_local(a0)}
    # the design's roots: which side of each circle/sphere intersection it assembles on
    cL = V.sub(c_u, L0)
    p = V.axpy(-V.dot(cL, k_u), k_u, cL)
    s_u = V.dot(e1_u, V.cross(k_u, _direction(p)))
    dT = V.sub(V.axpy(t_ax, e0, L0), P["tie_inner"])
    pT = V.axpy(-V.dot(dT, e0), e0, dT)
    s_t = V.dot(g0, V.cross(e0, _direction(pT)))
    if abs(s_u) < MIN_ROOT_SINE or abs(s_t) < MIN_ROOT_SINE:  # design.py rejects these first; kept as a guard
        raise ValueError("invalid design: a loop is at a toggle at the design position")
    down = (a0[2] * a0[0], a0[2] * a0[1], a0[2] * a0[2] - 1.0)
    C0 = V.axpy(d.loaded_radius, _direction(down), P["wheel_center"])
    args = dict(design_ref=weakref.ref(d), side=float(d.side),
                c_l=c_l, e1_l=e1_l, e2_l=e2_l, k_l=k_l, r_l=r_l,
                c_u=c_u, e1_u=e1_u, e2_u=e2_u, k_u=k_u, r_u=r_u, s_u=math.copysign(1.0, s_u),
                l_ul=V.norm(o, V.sub(U0, L0)), tie_inner=P["tie_inner"],
                rack_gain=0.0 if d.is_rear else 1.0,
                l_t=V.norm(o, V.sub(T0, P["tie_inner"])), t_ax=t_ax, rho_t=rho_t, s_t=math.copysign(1.0, s_t),
                local=local, damper=None, damper_chassis=None if not d.has_damper else _t(d.damper_chassis),
                radius=d.loaded_radius, W0=P["wheel_center"], C0=C0)
    m = _Model(**args)
    rate = _kinematics(V.SCALAR, m, 0.0, 0.0)["vWz"]
    if abs(rate) < MIN_DESIGN_RATE * r_l:
        raise ValueError("invalid design: hardpoints.lca_outer: the wheel centre does not move vertically when the "
                         "lower arm turns at the design position, so travel cannot drive the linkage")
    if rate < 0.0:  # orient theta so that + is bump
        e2_l, k_l = V.scale(-1.0, e2_l), V.scale(-1.0, k_l)
        args.update(e2_l=e2_l, k_l=k_l)
        m = _Model(**args)
    if d.has_damper:
        D0 = _t(d.damper_outer)
        if d.damper_outer_on == "upright":
            args["damper"] = ("upright", to_local(V.sub(D0, L0)))
        else:  # coordinates along (axis, e1, e2) of the arm's circle, e2 = axis x e1
            c, e1, e2, k = (c_l, e1_l, e2_l, k_l) if d.damper_outer_on == "lca" else (c_u, e1_u, e2_u, k_u)
            Dc = V.sub(D0, c)
            args["damper"] = (d.damper_outer_on, (V.dot(Dc, k), V.dot(Dc, e1), V.dot(Dc, e2)))
    m = _Model(**args, upper=upper_run(m))  # (the upper loop's interval does not depend on the damper)
    r0 = reach_at(m, 0.0)
    if not r0["theta_hi"] - r0["theta_lo"] >= MIN_RUN_RAD:
        raise ValueError(f"invalid design: the linkage moves less than {MIN_RUN_RAD:.2g} rad of the lower arm about "
                         "the design position before a loop toggles or the travel turns back")
    return m
