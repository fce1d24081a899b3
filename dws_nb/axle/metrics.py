"""The axle outputs of CONVENTIONS.md ("Outputs (axle)") from solved axle poses.

Keys, units and sign rules are those of the CONVENTIONS table (:data:`AXLE_OUTPUTS`
repeats each in one line).  With C_L, C_R the contact patches, v_L, v_R the front-view
(YZ) velocities per mm of travel of the upright-fixed points at them, n = (0, sin psi,
cos psi) the ground plane's normal in body axes (psi the body's roll relative to the
ground), T the design track, l the wheelbase:

- steer angles: delta = -side (toe - toe_design), + = the wheel heads left;
- Ackermann (OptimumK), where both wheels steer the same way: inner/outer by the turn's
  direction (the sign of delta_L + delta_R), cot d_o - cot d_i* = T/l,
  100 (d_i - d_o) / (d_i* - d_o); and from the inner wheel: cot d_o* - cot d_i = T/l,
  100 (d_i - d_o) / (d_i - d_o*);
- turning radius: the outer front contact patch's distance from the turning centre on
  the rear axle line x = x_front - l, along the normal to its heading: (C_o,x - x_rear) / sin d_o;
- kinematic roll centre: where the lines through C_L and C_R normal to v_L and v_R meet;
- roll camber and roll steer: d(camber - side psi) / d psi and d toe / d psi (deg/deg),
  analytic from the roll constraint (t_L + t_R = 2 heave, n . (C_L - C_R) = 0):
  d t_L / d psi = -n'.(C_L - C_R) / (n.C_L' + n.C_R'), d t_R / d psi = -d t_L / d psi.

Outputs that need the wheelbase are absent (not in the table) without it; those of a
steered axle are absent on a rear one; where a quantity is undefined (straight ahead,
a roll centre at infinity, a toggle) it is NaN with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from ..corner import metrics as M
from ..corner.metrics import AT_INFINITY_MM, contact_rates
from .model import Axle
from .solve import AxlePose

Array = NDArray[np.float64]

__all__ = ["AXLE_OUTPUTS", "AxleMetrics", "axle_output_keys", "compute_axle", "STRAIGHT_DEG"]

#: Below this |steer angle| of the outer wheel (deg) the axle is straight ahead: Ackermann
#: and the turning radius are undefined.
STRAIGHT_DEG = 1e-6

#: (key, unit, one-line definition and sign rule), in the order of CONVENTIONS.md.
AXLE_OUTPUTS: tuple[tuple[str, str, str], ...] = (
    ("travel_mm_left", "mm", "left wheel-centre travel from design, + = bump"),
    ("travel_mm_right", "mm", "right wheel-centre travel from design, + = bump"),
    ("body_roll_deg", "deg", "body roll relative to the ground plane, + = left side up (ISO 8855)"),
    ("steer_deg_left", "deg", "left road-wheel steer angle from design, -(toe - toe_design); + = heads left"),
    ("steer_deg_right", "deg", "right road-wheel steer angle from design, toe - toe_design; + = heads left"),
    ("ackermann_pct", "%", "100 (d_i - d_o) / (d_i* - d_o), cot d_o - cot d_i* = track / wheelbase (OptimumK)"),
    ("ackermann_outer_pct", "%", "100 (d_i - d_o) / (d_i - d_o*), cot d_o* - cot d_i = track / wheelbase"),
    ("turning_radius_mm", "mm", "outer front contact patch to the turning centre on the rear axle line"),
    ("roll_center_y_mm", "mm", "axle kinematic roll centre, y: the contact patches' front-view velocity normals meet"),
    ("roll_center_z_mm", "mm", "axle kinematic roll centre, z above the design ground (body axes)"),
    ("roll_center_height_mm", "mm", "axle kinematic roll centre's height above the rolled ground plane"),
    ("camber_ground_deg_left", "deg", "left camber relative to the ground: camber - body_roll; - = top leans inboard"),
    ("camber_ground_deg_right", "deg", "right camber relative to the ground: camber + body_roll"),
    ("roll_camber_deg_per_deg_left", "deg/deg", "d camber_ground_left / d roll (analytic)"),
    ("roll_camber_deg_per_deg_right", "deg/deg", "d camber_ground_right / d roll (analytic)"),
    ("roll_steer_deg_per_deg_left", "deg/deg", "d toe_left / d roll (analytic); + = toe-in as the left side rises"),
    ("roll_steer_deg_per_deg_right", "deg/deg", "d toe_right / d roll (analytic)"),
    ("track_mm", "mm", "front-view (YZ) distance between the contact patches"),
    ("track_change_mm", "mm", "track_mm minus the design track; + = wider"),
)
UNITS: Mapping[str, str] = {k: u for k, u, _ in AXLE_OUTPUTS}
HELP: Mapping[str, str] = {k: h for k, _, h in AXLE_OUTPUTS}
_STEER_KEYS = ("steer_deg_left", "steer_deg_right")
_WHEELBASE_KEYS = ("ackermann_pct", "ackermann_outer_pct", "turning_radius_mm")

# why an axle output is NaN on an assembled pose (bit flags per row)
A_STRAIGHT, A_RC_FAR, A_RATES = 1, 2, 4
REASONS: Mapping[int, tuple[str, tuple[str, ...]]] = {
    A_STRAIGHT: (f"the axle does not turn (the outer wheel's steer angle is below {STRAIGHT_DEG:g} deg, or the "
                 "wheels steer opposite ways: a toe change, not a turn)", _WHEELBASE_KEYS),
    A_RC_FAR: ("the axle's roll centre is at infinity (the contact patches' front-view velocity normals are "
               "parallel)", ("roll_center_y_mm", "roll_center_z_mm", "roll_center_height_mm")),
    A_RATES: ("the roll rates are undefined (a corner at a toggle, or the contact patches do not move across "
              "the ground plane)", ("roll_camber_deg_per_deg_left", "roll_camber_deg_per_deg_right",
                                    "roll_steer_deg_per_deg_left", "roll_steer_deg_per_deg_right")),
}
_DEG = 180.0 / math.pi


def axle_output_keys(ax: Axle) -> tuple[str, ...]:
    """The axle output keys ``ax`` has data for: steer angles on a steered axle, Ackermann
    and turning radius also need the wheelbase."""
    keys = []
    for k, _, _ in AXLE_OUTPUTS:
        if k in _STEER_KEYS and not ax.steered:
            continue
        if k in _WHEELBASE_KEYS and not (ax.steered and ax.vehicle.wheelbase is not None):
            continue
        keys.append(k)
    return tuple(keys)


@dataclass(frozen=True, eq=False)
class AxleMetrics:
    """The outputs of ``n`` axle poses: ``axle`` key -> ``(n,)``, ``left`` / ``right`` the
    corners' :class:`~dws_nb.corner.metrics.Metrics`, ``flags`` the :data:`REASONS` bits."""

    axle: dict
    left: M.Metrics
    right: M.Metrics
    flags: Array

    def note(self, i: int) -> str:
        """The undefined outputs of row ``i`` and why, or ''."""
        parts = []
        bits = int(self.flags[i])
        for bit, (text, keys) in REASONS.items():
            ks = [k for k in keys if k in self.axle]
            if bits & bit and ks:
                parts.append(f"{', '.join(ks)} undefined: {text}")
        for name, met in (("left", self.left), ("right", self.right)):
            n = met.note((i,))
            if n:
                parts.append(f"{name}: {n}")
        return "; ".join(parts)

    @property
    def reasons(self) -> dict[str, str]:
        """Column key -> why it is NaN somewhere among the assembled rows."""
        out: dict[str, str] = {}
        bits = int(np.bitwise_or.reduce(np.asarray(self.flags, dtype=np.int64), axis=None, initial=0))
        for bit, (text, keys) in REASONS.items():
            if bits & bit:
                out.update({k: text for k in keys if k in self.axle})
        for name, met in (("left", self.left), ("right", self.right)):
            out.update({f"{k}_{name}": why for k, why in met.reasons.items()})
        return out


def _steer_angles(ax: Axle, ml: M.Metrics, mr: M.Metrics) -> tuple[Array, Array]:
    """Left and right steer angles from design (rad, + = heads left)."""
    toe0 = ax.design_toe_deg
    return (-np.radians(np.asarray(ml["toe_deg"]) - toe0[0]), np.radians(np.asarray(mr["toe_deg"]) - toe0[1]))


def ackermann(inner_rad: Array, outer_rad: Array, track_mm: float, wheelbase_mm: float) -> tuple[Array, Array]:
    """Both Ackermann percentages of CONVENTIONS.md from the inner and outer wheels' steer
    angles (rad, both >= 0, same turn): (OptimumK's, from the outer wheel; from the inner wheel)."""
    ratio = track_mm / wheelbase_mm
    ideal_inner = np.arctan2(1.0, 1.0 / np.tan(outer_rad) - ratio)
    ideal_outer = np.arctan2(1.0, 1.0 / np.tan(inner_rad) + ratio)
    diff = inner_rad - outer_rad
    return 100.0 * diff / (ideal_inner - outer_rad), 100.0 * diff / (inner_rad - ideal_outer)


def compute_axle(pose: AxlePose) -> AxleMetrics:
    """Every axle output and both corners' outputs for solved axle poses ``(n,)``.

    Infeasible rows are NaN (``pose.message_at`` says why); outputs undefined on an
    assembled row are NaN with a reason (:meth:`AxleMetrics.note`).
    """
    ax = pose.axle
    keys = axle_output_keys(ax)
    ml, mr = M.compute(pose.left), M.compute(pose.right)
    ok = np.asarray(pose.ok)
    n = ok.shape[0]
    out: dict[str, Array] = {}
    flags = np.zeros(n, dtype=np.int64)
    psi = pose.body_roll_rad
    cl, cr = pose.left.contact_patch, pose.right.contact_patch
    with np.errstate(divide="ignore", invalid="ignore"):
        out["travel_mm_left"] = np.asarray(pose.left.travel_mm, dtype=np.float64)
        out["travel_mm_right"] = np.asarray(pose.right.travel_mm, dtype=np.float64)
        out["body_roll_deg"] = _DEG * psi
        if ax.steered:
            dl, dr = _steer_angles(ax, ml, mr)
            out["steer_deg_left"], out["steer_deg_right"] = _DEG * dl, _DEG * dr
            if ax.vehicle.wheelbase is not None:
                left_turn = dl + dr >= 0.0
                inner = np.where(left_turn, dl, -dr)
                outer = np.where(left_turn, dr, -dl)
                c_out = np.where(left_turn[:, None], cr, cl)
                straight = ~((outer * _DEG >= STRAIGHT_DEG) & (inner > 0.0))
                pct, pct_outer = ackermann(inner, outer, ax.track_mm, ax.vehicle.wheelbase)
                x_front = 0.5 * (ax.left.wheel_center[0] + ax.right.wheel_center[0])
                radius = (c_out[:, 0] - (x_front - ax.vehicle.wheelbase)) / np.sin(outer)
                for k, v in (("ackermann_pct", pct), ("ackermann_outer_pct", pct_outer), ("turning_radius_mm", radius)):
                    out[k] = np.where(straight, np.nan, v)
                flags |= np.where(straight & ok, A_STRAIGHT, 0)
        # the axle's kinematic roll centre: (P - C) . v = 0 on both sides, in front view
        rl, rr = contact_rates(pose.left), contact_rates(pose.right)
        vl, vr = rl["contact_point"], rr["contact_point"]
        det = vl[:, 1] * vr[:, 2] - vl[:, 2] * vr[:, 1]
        bl = cl[:, 1] * vl[:, 1] + cl[:, 2] * vl[:, 2]
        br = cr[:, 1] * vr[:, 1] + cr[:, 2] * vr[:, 2]
        y = (bl * vr[:, 2] - vl[:, 2] * br) / det
        z = (vl[:, 1] * br - bl * vr[:, 1]) / det
        mid = 0.5 * (cl + cr)
        far = ~((y - mid[:, 1]) ** 2 + (z - mid[:, 2]) ** 2 <= AT_INFINITY_MM ** 2)
        z_ground = float(np.mean(ax.design_contact_patches[:, 2]))
        nv = pose.ground_normal
        height = nv[:, 1] * (y - mid[:, 1]) + nv[:, 2] * (z - mid[:, 2])
        for k, v in (("roll_center_y_mm", y), ("roll_center_z_mm", z - z_ground), ("roll_center_height_mm", height)):
            out[k] = np.where(far, np.nan, v)
        flags |= np.where(far & ok, A_RC_FAR, 0)
        out["camber_ground_deg_left"] = np.asarray(ml["camber_deg"]) - _DEG * psi
        out["camber_ground_deg_right"] = np.asarray(mr["camber_deg"]) + _DEG * psi
        # roll rates from the constraint t_L + t_R = 2 heave, n . (C_L - C_R) = 0
        dn = np.stack([np.zeros_like(psi), np.cos(psi), -np.sin(psi)], axis=-1)
        d = cl - cr
        b = dn[:, 1] * d[:, 1] + dn[:, 2] * d[:, 2]
        gp = (nv[:, 1] * (rl["contact_patch"][:, 1] + rr["contact_patch"][:, 1])
              + nv[:, 2] * (rl["contact_patch"][:, 2] + rr["contact_patch"][:, 2]))
        dtl = -b / gp / _DEG  # mm per deg of roll
        bad_rates = ~np.isfinite(dtl)
        for side, met, dt, s in (("left", ml, dtl, 1.0), ("right", mr, -dtl, -1.0)):
            out[f"roll_camber_deg_per_deg_{side}"] = np.asarray(met["camber_gain_deg_per_mm"]) * dt - s
            out[f"roll_steer_deg_per_deg_{side}"] = np.asarray(met["bump_steer_deg_per_mm"]) * dt
        flags |= np.where(bad_rates & ok, A_RATES, 0)
        out["track_mm"] = np.hypot(d[:, 1], d[:, 2])
        out["track_change_mm"] = out["track_mm"] - ax.track_mm
    data = {k: np.where(ok, np.asarray(out[k], dtype=np.float64), np.nan) for k in keys}
    return AxleMetrics(axle=data, left=ml, right=mr, flags=np.where(ok, flags, 0))
