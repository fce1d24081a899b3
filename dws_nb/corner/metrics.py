"""Every output of CONVENTIONS.md ("Outputs (hardpoint model)") from solved poses.

Keys, units and sign rules are exactly those of the CONVENTIONS table (:data:`OUTPUTS`
repeats each rule in one line).  With L = lca_outer, U = uca_outer (the steering axis
runs L -> U), a = the unit spin axis (outboard), W = wheel centre, r = loaded radius,
side = +1 left / -1 right: the contact patch is C = W + r d with d = unit(-z + a_z a);
the ground is z = z_g through the design's C; G and A_w are where the steering axis
meets the ground and the plane z = W_z; h = side unit(a x z) is the wheel's heading and
o = unit(a_x, a_y, 0) its outboard direction on the ground.

Rates (camber gain, bump steer, motion ratio and everything built on velocities: the
kinematic roll centre, the instant centres, anti-dive) are analytic, from the solver's
velocity analysis per mm of travel at fixed rack (:mod:`dws_nb.corner.solve`); nothing is
differenced between neighbouring sweep rows.  Where a quantity is undefined (parallel
arms, an instant centre at infinity, a steering axis parallel to the ground, a toggle)
it is NaN and :attr:`Metrics.reasons` says why; an instant centre or roll centre more
than :data:`AT_INFINITY_MM` from the contact patch counts as at infinity (a longer swing
arm is parallel arms within round-off), so no huge number is ever reported.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import weakref
from typing import Iterator, Mapping

import numpy as np
from numpy.typing import NDArray

from .. import _ops as V
from .._status import STATUS_INFEASIBLE, STATUS_SINGULAR
from .design import Design
from .model import model
from .result import CornerPose
from .solve import solve

Array = NDArray[np.float64]

__all__ = ["OUTPUTS", "OUTPUT_KEYS", "Metrics", "compute", "design_metrics", "output_keys", "steering_axis",
           "AT_INFINITY_MM", "contact_rates"]

#: An instant centre, swing arm or roll centre farther than this from the contact patch
#: (mm) is reported as at infinity (NaN): 1 km, far beyond any real swing arm.
AT_INFINITY_MM = 1e6
#: Below this |vertical component| of the unit steering axis, the axis is parallel to
#: the ground and its ground intersections are undefined.
FLAT_AXIS_SINE = 1e-9

#: (key, unit, one-line definition and sign rule), in the order of CONVENTIONS.md.
OUTPUTS: tuple[tuple[str, str, str], ...] = (
    ("camber_deg", "deg", "wheel plane to vertical, -asin(a_z); negative = top of the wheel leans inboard"),
    ("toe_deg", "deg", "SAE toe, atan2(a_x, side a_y); + = toe-in (front of the wheel towards the centreline)"),
    ("caster_deg", "deg", "side-view angle of L->U to the vertical; + = top (U) rearward of L"),
    ("kpi_deg", "deg", "front-view angle of L->U to the vertical; + = top (U) inboard of L"),
    ("scrub_radius_mm", "mm", "kingpin offset at ground (C - G).o; + = G inboard of C"),
    ("kingpin_offset_wc_mm", "mm", "(W - A_w).o; + = axis inboard of W"),
    ("caster_offset_ground_mm", "mm", "(G - C).h; + = G ahead of C"),
    ("mechanical_trail_mm", "mm", "normal trail = caster_offset_ground cos(caster); + = G ahead of C"),
    ("hub_offset_mm", "mm", "(W - A_w).h; + = W ahead of the axis"),
    ("roll_center_z_mm", "mm", "kinematic roll centre height above ground: C's front-view velocity normal at y = 0"),
    ("roll_center_planes_z_mm", "mm",
     "geometric roll centre height: line C -> (arm-plane instant axis at x = W_x) at y = 0"),
    ("fvic_y_mm", "mm", "front-view instant centre (velocity pole in the plane x = W_x), y"),
    ("fvic_z_mm", "mm", "front-view instant centre, z"),
    ("fvsa_mm", "mm", "front-view swing arm, YZ distance C -> FVIC; + = IC inboard of C"),
    ("svic_x_mm", "mm", "side-view instant centre (velocity pole in the plane y = W_y), x"),
    ("svic_z_mm", "mm", "side-view instant centre, z"),
    ("svsa_mm", "mm", "side-view swing arm, XZ distance C -> SVIC; + = IC behind C"),
    ("anti_dive_pct", "%", "front corner: 100 front_brake_fraction (wheelbase / cg_height) v_x / v_z of C under bump"),
    ("anti_squat_pct", "%",
     "rear corner, chassis-mounted differential: 100 rear_drive_fraction (wheelbase / cg_height) (-v_x / v_z) of W"),
    ("anti_lift_pct", "%",
     "rear corner, outboard brakes: 100 (1 - front_brake_fraction) (wheelbase / cg_height) (-v_x / v_z) of C"),
    ("track_change_mm", "mm", "change of C_y from design times side; + = outwards"),
    ("wheelbase_change_mm", "mm", "change of W_x from design; + = forward"),
    ("camber_gain_deg_per_mm", "deg/mm", "d camber / d travel (analytic, fixed rack)"),
    ("bump_steer_deg_per_mm", "deg/mm", "d toe / d travel (analytic, fixed rack); + = toe-in in bump"),
    ("damper_length_mm", "mm", "damper length |damper_outer - damper_chassis|"),
    ("motion_ratio", "-", "-d(damper length) / d travel (analytic); + = damper shortens in bump"),
    ("wheel_rate_n_per_mm", "N/mm", "spring_rate_n_per_mm motion_ratio^2"),
)
OUTPUT_KEYS: tuple[str, ...] = tuple(k for k, _, _ in OUTPUTS)
UNITS: Mapping[str, str] = {k: u for k, u, _ in OUTPUTS}
HELP: Mapping[str, str] = {k: h for k, _, h in OUTPUTS}

_DAMPER_KEYS = ("damper_length_mm", "motion_ratio")

# why an output is NaN on a pose that assembled (bit flags per element)
R_AXIS_FLAT, R_RC_KIN, R_RC_PLANES, R_FVIC, R_SVIC, R_ANTI_DIVE, R_RATES = 1, 2, 4, 8, 16, 32, 64
R_ANTI_SQUAT, R_ANTI_LIFT = 128, 256
REASONS: Mapping[int, tuple[str, tuple[str, ...]]] = {
    R_AXIS_FLAT: ("the steering axis is parallel to the ground, so it meets neither the ground nor the plane "
                  "z = W_z", ("scrub_radius_mm", "kingpin_offset_wc_mm", "caster_offset_ground_mm",
                              "mechanical_trail_mm", "hub_offset_mm")),
    R_RC_KIN: ("the kinematic roll centre is at infinity (the contact patch's front-view velocity is horizontal "
               "or its normal does not cross the centreline)", ("roll_center_z_mm",)),
    R_RC_PLANES: ("the arm-plane roll centre is at infinity (the arm planes are parallel, their instant axis "
                  "does not cross the plane x = W_x, or the line from the contact patch does not cross the "
                  "centreline)", ("roll_center_planes_z_mm",)),
    R_FVIC: ("the front-view instant centre is at infinity: the upright translates in front view (arms "
             "parallel in front view)", ("fvic_y_mm", "fvic_z_mm", "fvsa_mm")),
    R_SVIC: ("the side-view instant centre is at infinity: the upright translates in side view (arms parallel "
             "in side view)", ("svic_x_mm", "svic_z_mm", "svsa_mm")),
    R_ANTI_DIVE: ("anti-dive is undefined: the contact patch does not move vertically", ("anti_dive_pct",)),
    R_ANTI_SQUAT: ("anti-squat is undefined: the wheel centre does not move vertically", ("anti_squat_pct",)),
    R_ANTI_LIFT: ("anti-lift is undefined: the contact patch does not move vertically", ("anti_lift_pct",)),
    R_RATES: ("rates per mm of travel are undefined at a toggle",
              ("roll_center_z_mm", "fvic_y_mm", "fvic_z_mm", "fvsa_mm", "svic_x_mm", "svic_z_mm", "svsa_mm",
               "anti_dive_pct", "anti_squat_pct", "anti_lift_pct", "camber_gain_deg_per_mm", "bump_steer_deg_per_mm",
               "motion_ratio", "wheel_rate_n_per_mm")),
}

_DEG = 180.0 / math.pi


_KEYS: "weakref.WeakKeyDictionary[Design, tuple[str, ...]]" = weakref.WeakKeyDictionary()


def output_keys(design: Design) -> tuple[str, ...]:
    """The output keys ``design`` has data for, in CONVENTIONS order: anti-dive (front
    corners) needs the vehicle's wheelbase, cg_height and front_brake_fraction; anti-lift
    (rear corners) the same; anti-squat (rear corners) wheelbase, cg_height and
    rear_drive_fraction; the damper keys a damper; the wheel rate a damper and a spring
    rate.  The others are always present.  (Cached per design: a design is a value.)"""
    keys = _KEYS.get(design)
    if keys is None:
        keys = _KEYS[design] = _output_keys(design)
    return keys


def _output_keys(design: Design) -> tuple[str, ...]:
    keys = []
    veh, rear = design.vehicle, design.is_rear
    for k in OUTPUT_KEYS:
        if k == "anti_dive_pct" and (rear or not veh.has_anti_dive_data):
            continue
        if k == "anti_lift_pct" and not (rear and veh.has_anti_dive_data):
            continue
        if k == "anti_squat_pct" and not (rear and veh.has_anti_squat_data):
            continue
        if k in _DAMPER_KEYS and not design.has_damper:
            continue
        if k == "wheel_rate_n_per_mm" and not (design.has_damper and design.vehicle.spring_rate_n_per_mm is not None):
            continue
        keys.append(k)
    return tuple(keys)


@dataclass(frozen=True, eq=False)
class Metrics(Mapping):
    """The outputs of one pose or many: a mapping key -> float or array ``S``.

    ``data`` is that dict; ``flags`` holds, per element, the bits of :data:`REASONS` for outputs that are NaN on
    an assembled pose; ``reasons`` lists them as text, ``notes`` per element.
    """

    data: dict
    flags: object
    status_code: object

    def __getitem__(self, key: str):
        return self.data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.data)

    def __len__(self) -> int:
        return len(self.data)

    @property
    def reasons(self) -> dict[str, str]:
        """key -> why it is NaN somewhere among the assembled poses (keys that are
        present in this result only)."""
        out: dict[str, str] = {}
        bits = int(np.bitwise_or.reduce(np.asarray(self.flags, dtype=np.int64), axis=None, initial=0))
        for bit, (text, keys) in REASONS.items():
            if bits & bit:
                for k in keys:
                    if k in self.data:
                        out.setdefault(k, text)
        return out

    def note(self, index: tuple = ()) -> str:
        """The undefined outputs of element ``index`` and why, or ''."""
        return _note(int(np.asarray(self.flags)[index]), self.data)


def _note(bits: int, present) -> str:
    parts = []
    for bit, (text, keys) in REASONS.items():
        if bits & bit:
            ks = [k for k in keys if k in present]
            if ks:
                parts.append(f"{', '.join(ks)} undefined: {text}")
    return "; ".join(parts)


def _far(o, *offsets):
    """True where the planar offset is beyond AT_INFINITY_MM (or NaN)."""
    s = offsets[0] * offsets[0]
    for x in offsets[1:]:
        s = s + x * x
    return o.not_(s <= AT_INFINITY_MM * AT_INFINITY_MM)


def _ratio(o, a, b):
    """``a / b`` for an output that is masked (NaN, with its flag) wherever ``b`` is 0: on
    arrays the plain quotient (inf or NaN there, under the caller's errstate), a third of the
    numpy calls of ``o.div``; on one pose ``o.div`` (NaN there: Python raises on 0)."""
    return a / b if o.is_array else o.div(a, b, math.nan)


def _dot_xy(a: V.Vec, h) -> object:
    """``a . h`` for a horizontal ``h`` given by its x and y components (the sum without
    ``a_z 0``: the same value, ``a`` being finite wherever ``h`` is, and the outputs adding
    0 or NaN after it; tests/test_corner_metrics.py checks it against the full product)."""
    return a[0] * h[0] + a[1] * h[1]


def _values(o, m, k: dict, keys: tuple[str, ...]) -> tuple[dict, object]:
    """The outputs from the solver's pose ``k`` of model ``m`` (components, ``ops`` o)."""
    d = m.design
    side = m.side
    z_g = m.C0[2]
    nan = math.nan
    L, U, W, C, a = k["L"], k["U"], k["W"], k["C"], k["a"]
    w, vL = k["w"], k["vL"]
    out: dict = {}
    flags = 0
    # wheel plane
    a_h = o.hypot(a[0], a[1])
    out["camber_deg"] = -_DEG * o.atan2(a[2], a_h)
    out["toe_deg"] = _DEG * o.atan2(a[0], side * a[1])
    # steering axis
    kv = k["dUL"]  # U - L, and its length l_ul, as the solver has them
    caster = o.atan2(-kv[0], kv[2])
    out["caster_deg"] = _DEG * caster
    out["kpi_deg"] = _DEG * o.atan2(-side * kv[1], kv[2])
    flat = abs(kv[2]) <= FLAT_AXIS_SINE * k["l_ul"]
    kz = o.where(flat, 1.0, kv[2])
    G = V.axpy((z_g - L[2]) / kz, kv, L)
    A_w = V.axpy((W[2] - L[2]) / kz, kv, L)
    inv_ah = o.div(1.0, a_h, nan)
    ov = (a[0] * inv_ah, a[1] * inv_ah)  # horizontal: their z components are 0
    hv = (side * a[1] * inv_ah, -side * a[0] * inv_ah)
    CG = V.sub(C, G)
    WA = V.sub(W, A_w)
    und = o.where(flat, nan, 0.0)
    out["scrub_radius_mm"] = _dot_xy(CG, ov) + und
    out["kingpin_offset_wc_mm"] = _dot_xy(WA, ov) + und
    cog = -_dot_xy(CG, hv) + und
    out["caster_offset_ground_mm"] = cog
    out["mechanical_trail_mm"] = cog * o.cos(caster)
    out["hub_offset_mm"] = _dot_xy(WA, hv) + und
    flags = o.where(flat, R_AXIS_FLAT, 0)
    # the upright-fixed point at C, per mm of travel
    vC = V.add(vL, V.cross(w, V.sub(C, L)))
    rc = C[2] + C[1] * _ratio(o, vC[1], vC[2]) - z_g
    bad = o.or_(_far(o, rc), o.not_(abs(vC[2]) > 0.0))
    out["roll_center_z_mm"] = o.where(bad, nan, rc)
    flags = flags + o.where(bad, R_RC_KIN, 0)
    # arm-plane instant axis
    # each arm's plane: through its pivot axis (centre c and direction k of its circle) and its outer joint
    uf, lf = m.c_u, m.c_l
    nu = V.cross(m.k_u, V.sub(U, uf))
    nl = V.cross(m.k_l, V.sub(L, lf))
    r1 = V.dot(nu, uf) - nu[0] * W[0]
    r2 = V.dot(nl, lf) - nl[0] * W[0]
    det = nu[1] * nl[2] - nu[2] * nl[1]
    inv = _ratio(o, 1.0, det)
    icy = (r1 * nl[2] - nu[2] * r2) * inv
    icz = (nu[1] * r2 - nl[1] * r1) * inv
    rcp = C[2] - C[1] * _ratio(o, icz - C[2], icy - C[1]) - z_g
    bad = o.or_(_far(o, icy - C[1], icz - C[2]), _far(o, rcp))
    out["roll_center_planes_z_mm"] = o.where(bad, nan, rcp)
    flags = flags + o.where(bad, R_RC_PLANES, 0)
    # front-view velocity pole in the plane x = W_x
    rx = W[0] - L[0]
    inv = _ratio(o, 1.0, w[0])
    fy = L[1] - (vL[2] - w[1] * rx) * inv
    fz = L[2] + (vL[1] + w[2] * rx) * inv
    dy, dz = fy - C[1], fz - C[2]
    bad = _far(o, dy, dz)
    fvsa = o.hypot(dy, dz) * o.where(dy * side <= 0.0, 1.0, -1.0)
    out["fvic_y_mm"] = o.where(bad, nan, fy)
    out["fvic_z_mm"] = o.where(bad, nan, fz)
    out["fvsa_mm"] = o.where(bad, nan, fvsa)
    flags = flags + o.where(bad, R_FVIC, 0)
    # side-view velocity pole in the plane y = W_y
    ry = W[1] - L[1]
    inv = _ratio(o, 1.0, w[1])
    sx = L[0] + (vL[2] + w[0] * ry) * inv
    sz = L[2] + (w[2] * ry - vL[0]) * inv
    dx, dz = sx - C[0], sz - C[2]
    bad = _far(o, dx, dz)
    svsa = o.hypot(dx, dz) * o.where(dx <= 0.0, 1.0, -1.0)
    out["svic_x_mm"] = o.where(bad, nan, sx)
    out["svic_z_mm"] = o.where(bad, nan, sz)
    out["svsa_mm"] = o.where(bad, nan, svsa)
    flags = flags + o.where(bad, R_SVIC, 0)
    if "anti_dive_pct" in keys:
        veh = d.vehicle
        tan = _ratio(o, vC[0], vC[2])
        bad = o.not_(abs(vC[2]) > 0.0)
        out["anti_dive_pct"] = o.where(bad, nan, 100.0 * veh.front_brake_fraction * veh.wheelbase / veh.cg_height * tan)
        flags = flags + o.where(bad, R_ANTI_DIVE, 0)
    if "anti_squat_pct" in keys:  # the drive force acts at the wheel centre (inboard drive)
        veh = d.vehicle
        vW = V.add(vL, V.cross(w, V.sub(W, L)))
        bad = o.not_(abs(vW[2]) > 0.0)
        out["anti_squat_pct"] = o.where(bad, nan, -100.0 * veh.rear_drive_fraction * veh.wheelbase / veh.cg_height
                                        * _ratio(o, vW[0], vW[2]))
        flags = flags + o.where(bad, R_ANTI_SQUAT, 0)
    if "anti_lift_pct" in keys:  # the brake force acts at the contact patch (outboard brakes)
        veh = d.vehicle
        bad = o.not_(abs(vC[2]) > 0.0)
        out["anti_lift_pct"] = o.where(bad, nan, -100.0 * (1.0 - veh.front_brake_fraction) * veh.wheelbase
                                       / veh.cg_height * _ratio(o, vC[0], vC[2]))
        flags = flags + o.where(bad, R_ANTI_LIFT, 0)
    out["track_change_mm"] = (C[1] - m.C0[1]) * side
    out["wheelbase_change_mm"] = W[0] - m.W0[0]
    # rates: da/d travel = w x a
    da = V.cross(w, a)
    out["camber_gain_deg_per_mm"] = -_DEG * da[2] * inv_ah
    out["bump_steer_deg_per_mm"] = _DEG * side * (a[1] * da[0] - a[0] * da[1]) * inv_ah * inv_ah
    if d.has_damper:
        Dv = V.sub(k["D"], m.damper_chassis)
        length = V.norm(o, Dv)
        out["damper_length_mm"] = length
        mr = -V.dot(k["vD"], Dv) / length
        out["motion_ratio"] = mr
        if "wheel_rate_n_per_mm" in keys:
            out["wheel_rate_n_per_mm"] = d.vehicle.spring_rate_n_per_mm * mr * mr
    return {key: out[key] for key in keys}, flags


def compute(pose: CornerPose) -> Metrics:
    """Every output of CONVENTIONS.md for a solved pose (scalar or array), as :class:`Metrics`.

    Infeasible elements are NaN (the pose's ``message`` says why); outputs that are
    undefined on an assembled pose are NaN with a reason (``Metrics.reasons``); at a
    singular pose (a toggle) the rates are NaN.
    """
    m = model(pose.design)
    keys = output_keys(pose.design)
    if pose.shape == ():
        if pose.status_code == STATUS_INFEASIBLE:
            return Metrics({k: math.nan for k in keys}, 0, pose.status_code)
        values, flags = _values(V.SCALAR, m, pose._k, keys)
        if pose.status_code == STATUS_SINGULAR:
            flags |= R_RATES
        return Metrics(values, int(flags), pose.status_code)
    with np.errstate(divide="ignore", invalid="ignore"):
        values, flags = _values(V.ARRAY, m, pose._k, keys)
    shape = pose.shape
    code = np.asarray(pose.status_code)
    if not (type(flags) is np.ndarray and flags.shape == shape and flags.dtype == np.int64):
        flags = np.broadcast_to(np.asarray(flags, dtype=np.int64), shape)
    if not code.any():  # every element ok (the common sweep): the values as they are, where in shape
        values = {k: v if type(v) is np.ndarray and v.shape == shape and v.dtype == np.float64 else
                  np.array(np.broadcast_to(np.asarray(v, dtype=np.float64), shape)) for k, v in values.items()}
        return Metrics(values, flags, code)
    values = {k: np.broadcast_to(np.asarray(v, dtype=np.float64), shape) for k, v in values.items()}
    ok = code != STATUS_INFEASIBLE
    flags = np.where(ok, flags | np.where(code == STATUS_SINGULAR, R_RATES, 0), 0)
    values = {k: np.where(ok, v, np.nan) for k, v in values.items()}
    return Metrics(values, flags, code)


def contact_rates(pose: CornerPose) -> dict[str, Array]:
    """The contact patch's rates per mm of travel (fixed rack), for axle analyses.

    Returns
    -------
    dict
        ``"contact_patch"``: d C / d travel ``S + (3,)`` of the contact patch C = W + r d
        (the geometric point, which slides round the tyre as the wheel cambers);
        ``"contact_point"``: ``S + (3,)``, the velocity per mm of travel of the
        upright-fixed point at C (the one whose front-view normal gives the kinematic
        roll centre).  NaN where the pose did not assemble or is at a toggle.
    """
    k = pose._k
    o = V.ARRAY if pose.shape != () else V.SCALAR
    with np.errstate(divide="ignore", invalid="ignore"):
        L, W, C, a, w, vL = k["L"], k["W"], k["C"], k["a"], k["w"], k["vL"]
        vC = V.add(vL, V.cross(w, V.sub(C, L)))
        vW = V.add(vL, V.cross(w, V.sub(W, L)))
        # C = W + r d, d = q / |q|, q = a_z a - z: dq = da_z a + a_z da, da = w x a
        da = V.cross(w, a)
        q = (a[2] * a[0], a[2] * a[1], a[2] * a[2] - 1.0)
        dq = V.axpy(da[2], a, V.scale(a[2], da))
        qn = V.norm(o, q)
        dn = V.scale(1.0 / qn, q)
        dd = V.scale(1.0 / qn, V.axpy(-V.dot(dn, dq), dn, dq))
        dC = V.axpy(model(pose.design).radius, dd, vW)
    ok = np.asarray(pose.ok)
    out = {}
    for name, v in (("contact_patch", dC), ("contact_point", vC)):
        arr = np.stack([np.broadcast_to(np.asarray(c, dtype=np.float64), pose.shape) for c in v], axis=-1)
        out[name] = np.where(ok[..., None], arr, np.nan)
    return out


def design_metrics(design: Design) -> Metrics:
    """The outputs at the design position (travel 0, rack 0), as floats."""
    return compute(solve(design, 0.0, 0.0))


def steering_axis(lca_outer, uca_outer, side: float = 1.0) -> dict[str, Array]:
    """Caster and KPI (deg) of the steering axis L -> U, with CONVENTIONS' signs.

    ``lca_outer``, ``uca_outer``: ``(..., 3)`` ISO 8855 (mm or any unit); ``side`` +1 for a
    left corner.  caster: + = U rearward of L; kpi: + = U inboard of L.
    """
    L = np.asarray(lca_outer, dtype=np.float64)
    U = np.asarray(uca_outer, dtype=np.float64)
    if L.shape[-1:] != (3,) or U.shape[-1:] != (3,):
        raise ValueError(f"lca_outer and uca_outer must have shape (..., 3), got {L.shape} and {U.shape}")
    k = U - L
    return {"caster_deg": np.degrees(np.arctan2(-k[..., 0], k[..., 2])),
            "kpi_deg": np.degrees(np.arctan2(-side * k[..., 1], k[..., 2]))}

