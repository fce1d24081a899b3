"""What the corner solver returns: :class:`CornerPose`, with a message per point."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
import math

import numpy as np
from numpy.typing import NDArray

from .. import _ops as V
from .._status import STATUS_OK, STATUS_SINGULAR, StatusMixin
from .design import Design, POINT_NAMES, DAMPER_POINT_NAMES
from .kinematics import _EXTREMUM, _HALF_TURN, _NONE, _TIE, _UPPER, _kinematics
from .model import MAX_STEPS, TOGGLE_TOL_MM, _Model, model
from .beyond import beyond

Array = NDArray[np.float64]


# --------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------

#: The solved points: hardpoint names (mm), chassis frame.
POSE_POINTS = POINT_NAMES + DAMPER_POINT_NAMES


@dataclass(frozen=True, eq=False)
class CornerPose(StatusMixin):
    """What :func:`solve` returns, for scalar inputs or arrays of one broadcast shape ``S``.

    Attributes
    ----------
    design : the :class:`~dws_nb.corner.design.Design`.
    travel_mm, rack_mm : float or array ``S``: the inputs (for :func:`solve_lca_angle`,
        the travel the angle gives).
    status_code : 0 ok, 1 infeasible, 2 singular (``status`` gives the names).
    lca_angle_rad, uca_angle_rad : the arms' rotations from the design (NaN where
        infeasible); + lca_angle = towards bump.
    points : name -> ``S + (3,)`` (mm), every hardpoint in the pose (NaN where infeasible).
    spin_axis : ``S + (3,)`` unit, outboard.  contact_patch : ``S + (3,)`` (mm).
    residual_mm : float or array ``S``: the largest violation of any link length, rigid
        upright distance or the travel target (mm).
    """

    design: Design
    travel_mm: object
    rack_mm: object
    status_code: object
    _k: dict = field(repr=False)
    _info: dict = field(repr=False)

    @property
    def lca_angle_rad(self):
        return self._info["theta"]

    @property
    def uca_angle_rad(self):
        return self._k["phi"]

    @cached_property
    def points(self) -> dict[str, Array]:
        k, d = self._k, self.design
        comp = {"uca_outer": k["U"], "lca_outer": k["L"], "tie_inner": k["I"], "tie_outer": k["T"],
                "wheel_center": k["W"], "spindle_point": k["S"]}
        if d.has_damper:
            comp["damper_outer"] = k["D"]
        nan = ~np.asarray(self.ok)
        out = {}
        for name in POSE_POINTS:
            if name in comp:
                out[name] = _as_points(comp[name], self.shape)
            elif getattr(d, name, None) is not None:
                out[name] = np.broadcast_to(getattr(d, name), self.shape + (3,)).copy()
            else:
                continue
            if nan.any():
                out[name][nan] = np.nan
        return out

    @cached_property
    def spin_axis(self) -> Array:
        return _as_points(self._k["a"], self.shape)

    @cached_property
    def contact_patch(self) -> Array:
        return _as_points(self._k["C"], self.shape)

    @cached_property
    def residual_mm(self):
        """Max |violation| (mm) of every constraint the pose must keep; NaN where infeasible."""
        d, p = self.design, self.points
        dist = lambda x, y: np.linalg.norm(x - y, axis=-1)  # noqa: E731
        checks = [
            dist(p["lca_outer"], d.lca_front) - np.linalg.norm(d.lca_outer - d.lca_front),
            dist(p["lca_outer"], d.lca_rear) - np.linalg.norm(d.lca_outer - d.lca_rear),
            dist(p["uca_outer"], d.uca_front) - np.linalg.norm(d.uca_outer - d.uca_front),
            dist(p["uca_outer"], d.uca_rear) - np.linalg.norm(d.uca_outer - d.uca_rear),
            dist(p["tie_outer"], p["tie_inner"]) - np.linalg.norm(d.tie_outer - d.tie_inner),
            p["wheel_center"][..., 2] - d.wheel_center[2] - np.asarray(self.travel_mm),
            p["tie_inner"][..., 1] - d.tie_inner[1] - np.asarray(self.rack_mm) * model(d).rack_gain,
        ]
        rigid = ["lca_outer", "uca_outer", "tie_outer", "wheel_center", "spindle_point"]
        if d.damper_outer_on == "upright":
            rigid.append("damper_outer")
        for i, a in enumerate(rigid):
            for b_ in rigid[i + 1:]:
                checks.append(dist(p[a], p[b_]) - np.linalg.norm(getattr(d, a) - getattr(d, b_)))
        if d.damper_outer_on in ("lca", "uca"):
            arm = d.damper_outer_on
            for piv in ("front", "rear", "outer"):
                ref = getattr(d, f"{arm}_{piv}")
                checks.append(dist(p["damper_outer"], p[f"{arm}_{piv}"]) - np.linalg.norm(d.damper_outer - ref))
        r = np.max(np.abs(np.array(checks)), axis=0)
        return float(r) if np.ndim(r) == 0 else r

    @property
    def message(self):
        """Why each point is what it is: a str, or a list of str (row-major)."""
        if self.shape == ():
            return message_at(self, ())
        return [message_at(self, i) for i in np.ndindex(self.shape)]


def _as_points(v: V.Vec, shape: tuple) -> Array:
    return np.stack([np.broadcast_to(np.asarray(c, dtype=np.float64), shape) for c in v], axis=-1)


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _loop_name(which: int) -> str:
    return "upper loop" if which == _UPPER else "tie-rod loop"


def _loop_phrase(m: _Model, which: int) -> str:
    if which == _UPPER:
        return (f"the upper loop (the upright, {m.l_ul:.1f} mm between its ball joints, to the upper arm) "
                "cannot close")
    return f"the tie-rod loop (the tie rod, {m.l_t:.1f} mm long, to the steering arm) cannot close"


def message_at(r: CornerPose, i: tuple) -> str:
    m = model(r.design)
    info = {k: np.asarray(v)[i] for k, v in r._info.items()}
    travel, rack = float(np.asarray(r.travel_mm)[i]), float(np.asarray(r.rack_mm)[i])
    code = int(np.asarray(r.status_code)[i])
    if "angle_in" in r._info:  # solve_lca_angle: the input is the lower arm's angle
        where = f"lower-arm angle {_fmt(float(info['angle_in']))} rad, rack {_fmt(rack)} mm"
    else:
        where = f"travel {_fmt(travel)} mm, rack {_fmt(rack)} mm"
    if code == STATUS_OK:
        return f"Assembles at {where}."
    if code == STATUS_SINGULAR:
        which = int(info["singular"])
        if which == _UPPER:
            why = ("the upper loop is at a toggle: the upper arm's outer joint moves perpendicular to the upright, "
                   "where the two assemblies merge")
        elif which == _TIE:
            why = ("the tie-rod loop is at a toggle: the tie rod is perpendicular to the path of tie_outer about "
                   "the steering axis, where the two assemblies merge")
        else:
            why = "the wheel centre's travel is at an extremum (it does not move vertically)"
        return f"Singular at {where}: {why}; rates per mm of travel are undefined."
    fail, reach, gap = int(info["fail"]), float(info["reach"]), float(info["gap"])
    if "angle_in" in r._info:  # the pose at that angle: which loop does not close there, by how much
        return f"Infeasible at {where}: {_loop_phrase(m, fail)}; it misses by {gap:.3g} mm."
    if fail == _NONE:  # never seen: the root is bracketed inside the reach
        return f"Infeasible at {where}: the travel root did not converge in {MAX_STEPS} steps."
    other = beyond(m, rack, travel)
    if not math.isfinite(reach):  # nothing at this rack is connected to the design position
        if fail == _EXTREMUM:
            why = ("the travel does not rise with the lower arm at its design angle (it is at an extremum there), "
                   "so travel cannot drive the linkage from the design position")
        else:
            why = (f"{_loop_phrase(m, fail)} with the lower arm at its design angle (it misses by {gap:.3g} mm), so "
                   "no pose at this rack is connected to the design position")
        if other is not None:
            why += (f"; the design's assembly meets this travel at a lower-arm angle of about {other['theta']:.4f} "
                    "rad, not connected to the design position")
        return f"Infeasible at {where}: {why}."
    limit = f"at this rack the wheel centre's travel is limited to {reach:.3f} mm"
    beyond_by = f"the target is {abs(travel - reach):.3g} mm beyond"
    if fail == _EXTREMUM:
        k = _kinematics(V.SCALAR, m, float(info["limit_theta"]), rack)
        loop, margin = ("upper loop", k["margin_u"]) if k["margin_u"] < k["margin_t"] else \
            ("tie-rod loop", k["margin_t"])
        if margin <= TOGGLE_TOL_MM:  # the fold is at the toggle itself
            limit += f", where the {loop} reaches a toggle (its two assemblies merge)"
        else:
            limit += f", where it turns back (the nearer toggle there: the {loop}, {margin:.3g} mm from it)"
    elif fail == _HALF_TURN:
        limit += (f", where the lower arm has turned half a turn ({math.pi:.4f} rad) from the design; the solver "
                  "searches no further")
    else:
        limit += (f", where the {_loop_name(fail)} reaches a toggle (its two assemblies merge; beyond it the loop "
                  "cannot close)")
    if other is None:
        return f"Infeasible at {where}: out of reach; {limit}; {beyond_by}."
    return (f"Infeasible at {where}: not connected to the design position at this rack; "
            f"{_obstacle(other)}; from the design position {limit}; {beyond_by}.")


def _obstacle(other: dict) -> str:
    """What separates the reach from where the design's assembly meets the target."""
    there = f"at a lower-arm angle of about {other['theta']:.4f} rad"
    if other["gap"] is None:
        return (f"the travel turns back at lower-arm angle {other['end']:.4f} rad, and the design's assembly meets "
                f"this travel only beyond that fold, {there} (moving the wheel from the design position cannot take "
                "the linkage there)")
    a, b, loop = other["gap"]
    between = f"between lower-arm angles {a:.4f} and {b:.4f} rad" if math.isfinite(b) else \
        f"just beyond lower-arm angle {a:.4f} rad"
    return (f"the linkage does not assemble {between} (the {_loop_name(loop)} cannot close there), and the "
            f"design's assembly meets this travel only beyond, {there}")
