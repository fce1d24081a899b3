"""Hardpoint designs: frozen dataclasses, JSON load/validate/save, mirroring, presets.

A design is one corner in ISO 8855 vehicle axes (x forward, y left, z up), lengths in
mm, as in the JSON format of CONVENTIONS.md.  The corner is ``front-left`` (outboard =
+y) or ``front-right`` (its mirror, outboard = -y); :func:`mirror` makes one from the
other.  ``rear-left`` and ``rear-right`` corners are the same linkage with the tie rod a
toe link whose inner joint is fixed to the chassis (the rack moves nothing).  The origin
is expected on the vehicle centreline (y = 0 is where the roll centres are taken).

A :class:`Design` is a value: frozen, compared by identity (``eq=False``), its points
read-only float arrays ``(3,)``.  Every construction validates, so
``dataclasses.replace(design, uca_outer=[...])`` is checked like a file: a bad value
raises ``ValueError`` naming the key (as its JSON path, e.g. ``hardpoints.uca_outer``)
and the problem, and nothing is half-applied.

The paper's model meets this one in :mod:`dws_nb.corner.from_paper`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
import json
import os
import tempfile
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from .. import _ops as V
from ..geometry import MAGNITUDE_REASON, MAX_MAGNITUDE, MIN_MAGNITUDE, as_finite
from ..geometry import short_repr as _short
from ..jsonfile import pairs_no_duplicates, parse_json_text, read_text_file, unknown_keys
from .model import model

Array = NDArray[np.float64]

__all__ = [
    "Design",
    "Vehicle",
    "POINT_NAMES",
    "DAMPER_POINT_NAMES",
    "DAMPER_BODIES",
    "CORNERS",
    "PRESETS",
    "PRESET_RANGES",
    "load_design",
    "design_from_json",
    "save_design",
    "design_from_dict",
    "design_to_dict",
    "design_json",
    "mirror",
    "load_preset",
    "preset_path",
]

#: The required hardpoints, in the order of CONVENTIONS.md.
POINT_NAMES: tuple[str, ...] = (
    "uca_front", "uca_rear", "uca_outer",
    "lca_front", "lca_rear", "lca_outer",
    "tie_inner", "tie_outer",
    "wheel_center", "spindle_point",
)
#: The optional damper's two points (both or neither).
DAMPER_POINT_NAMES: tuple[str, ...] = ("damper_chassis", "damper_outer")
#: The bodies ``damper_outer`` may be fixed to.
DAMPER_BODIES: tuple[str, ...] = ("lca", "uca", "upright")
#: Corner name -> side (+1 left, outboard = +y; -1 right, outboard = -y).  A front corner's
#: ``tie_inner`` rides on the rack; a rear corner's tie rod is a toe link whose inner joint
#: is fixed to the chassis (the rack moves nothing).
CORNERS: Mapping[str, int] = {"front-left": 1, "front-right": -1, "rear-left": 1, "rear-right": -1}
UNITS = "mm"
AXES = "ISO8855"

_TOP_KEYS = ("name", "units", "axes", "corner", "hardpoints", "damper_outer_on", "tire", "vehicle")
_REQUIRED_TOP = ("units", "axes", "corner", "hardpoints", "tire")
_TIRE_KEYS = ("loaded_radius",)
_VEHICLE_KEYS = ("wheelbase", "cg_height", "front_brake_fraction", "spring_rate_n_per_mm", "rear_drive_fraction")
#: Vehicle keys that are shares in [0, 1].
_FRACTION_KEYS = ("front_brake_fraction", "rear_drive_fraction")
_VEHICLE_MM_KEYS = ("wheelbase", "cg_height")

#: Two points closer than this are coincident, a link shorter than this has zero length (mm).
MIN_LENGTH_MM = 1e-3
#: Below this sine of the angle, two directions are in line (a toggle at the design
#: position, or a spin axis with no lateral component).
MIN_SINE = 1e-6

#: No coordinate of a design may exceed this in magnitude (mm): 100 m, larger than any
#: vehicle measured from its centreline and axle, and small enough that a coordinate's
#: round-off (1e5 * 1.1e-16 = 1e-11 mm) stays far below the solver's 1e-6 mm tolerances.
MAX_COORDINATE_MM = 1e5
#: No hardpoint may be farther than this from ``wheel_center`` (mm): 5 m, more than any
#: suspension's reach (a car's wishbones, tie rod and damper lie within some 1 m of it).
#: The app's hardpoint tab applies the same rule.
MAX_HARDPOINT_DISTANCE_MM = 5000.0
#: Shipped presets (``dws_nb/corner/presets/NAME.json``).
PRESETS: tuple[str, ...] = ("paper_baseline", "fs_front", "car_sla_front")
#: The travel and rack ranges (mm) each preset is checked to assemble over, everywhere
#: on the grid (tests/test_corner_solve.py; docs/PRESETS.md).
PRESET_RANGES: Mapping[str, Mapping[str, tuple[float, float]]] = {
    "paper_baseline": {"travel_mm": (-40.0, 40.0), "rack_mm": (-10.0, 10.0)},
    "fs_front": {"travel_mm": (-30.0, 30.0), "rack_mm": (-25.0, 25.0)},
    "car_sla_front": {"travel_mm": (-80.0, 80.0), "rack_mm": (-60.0, 60.0)},
}


# --------------------------------------------------------------------------------------
# The design values
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False, kw_only=True)
class Vehicle:
    """Whole-vehicle data some outputs need; each is optional (``None``).

    wheelbase : mm.  cg_height : mm, above the ground.  front_brake_fraction : share of
    the braking force on the front axle, in [0, 1] (the rear axle takes the rest).
    spring_rate_n_per_mm : the spring on the damper's axis (N/mm), for the wheel rate.
    rear_drive_fraction : share of the drive force on the rear axle, in [0, 1] (1 for
    rear-wheel drive), for a rear corner's anti-squat.
    """

    wheelbase: float | None = None
    cg_height: float | None = None
    front_brake_fraction: float | None = None
    spring_rate_n_per_mm: float | None = None
    rear_drive_fraction: float | None = None

    def __post_init__(self) -> None:
        errors: list[str] = []
        for key in _VEHICLE_KEYS:
            value = getattr(self, key)
            if value is None:
                continue
            limit = () if key in _VEHICLE_MM_KEYS else (MAX_MAGNITUDE, MAGNITUDE_REASON)  # mm, or N/mm and a share
            v = _number(value, f"vehicle.{key}", errors, *limit)
            if v is None:
                continue
            if key in _FRACTION_KEYS:
                if not 0.0 <= v <= 1.0:
                    errors.append(f"vehicle.{key}: must be between 0 and 1, got {v!r}")
            elif v <= 0.0:
                errors.append(f"vehicle.{key}: must be positive, got {v!r}")
            object.__setattr__(self, key, v)
        _raise(errors)

    @property
    def has_anti_dive_data(self) -> bool:
        """True when wheelbase, cg_height and front_brake_fraction are all given."""
        return None not in (self.wheelbase, self.cg_height, self.front_brake_fraction)

    @property
    def has_anti_squat_data(self) -> bool:
        """True when wheelbase, cg_height and rear_drive_fraction are all given."""
        return None not in (self.wheelbase, self.cg_height, self.rear_drive_fraction)


@dataclass(frozen=True, eq=False, kw_only=True)
class Design:
    """One corner's hardpoints (ISO 8855, mm) and the data the outputs need.

    Attributes
    ----------
    name : str
    corner : ``"front-left"``, ``"front-right"``, ``"rear-left"`` or ``"rear-right"`` (a
        rear corner's ``tie_inner`` is a toe link's chassis joint: the rack moves nothing).
    uca_front, uca_rear, uca_outer, lca_front, lca_rear, lca_outer, tie_inner, tie_outer,
    wheel_center, spindle_point : read-only arrays ``(3,)``, mm, chassis frame, at the
        design position (travel 0, rack 0).
    loaded_radius : float, mm (the JSON ``tire.loaded_radius``).
    damper_chassis, damper_outer : arrays ``(3,)`` or None; ``damper_outer_on`` names the
        body carrying ``damper_outer`` (``lca``, ``uca`` or ``upright``).
    vehicle : :class:`Vehicle`.
    """

    name: str = ""
    corner: str = "front-left"
    uca_front: Array
    uca_rear: Array
    uca_outer: Array
    lca_front: Array
    lca_rear: Array
    lca_outer: Array
    tie_inner: Array
    tie_outer: Array
    wheel_center: Array
    spindle_point: Array
    loaded_radius: float
    damper_chassis: Array | None = None
    damper_outer: Array | None = None
    damper_outer_on: str | None = None
    vehicle: Vehicle = field(default_factory=Vehicle)

    def __post_init__(self) -> None:
        errors: list[str] = []
        if not isinstance(self.name, str):
            errors.append(f"name: must be a string, got {_short(self.name)}")
        if not isinstance(self.corner, str) or self.corner not in CORNERS:
            errors.append(f"corner: must be one of {', '.join(map(repr, CORNERS))}, got {_short(self.corner)}")
        for key in POINT_NAMES + DAMPER_POINT_NAMES:
            value = getattr(self, key)
            if value is None and key in DAMPER_POINT_NAMES:
                continue
            object.__setattr__(self, key, _point(value, f"hardpoints.{key}", errors))
        errors += _reach_errors(self)
        r = _number(self.loaded_radius, "tire.loaded_radius", errors, MAX_HARDPOINT_DISTANCE_MM, _REACH_REASON)
        if r is not None:
            if r < MIN_LENGTH_MM:
                errors.append(f"tire.loaded_radius: must be positive (mm), got {r!r}")
            object.__setattr__(self, "loaded_radius", r)
        has = [self.damper_chassis is not None, self.damper_outer is not None]
        if any(has) and not all(has):
            missing = DAMPER_POINT_NAMES[has.index(False)]
            errors.append(f"hardpoints.{missing}: missing; a damper needs both damper_chassis and damper_outer")
        if all(has) and (not isinstance(self.damper_outer_on, str) or self.damper_outer_on not in DAMPER_BODIES):
            errors.append(f"damper_outer_on: must be one of {', '.join(map(repr, DAMPER_BODIES))} when the damper "
                          f"points are given, got {_short(self.damper_outer_on)}")
        if not any(has) and self.damper_outer_on is not None:
            errors.append(f"damper_outer_on: given ({_short(self.damper_outer_on)}) but the damper points "
                          "damper_chassis and damper_outer are not")
        if not isinstance(self.vehicle, Vehicle):
            errors.append(f"vehicle: must be a Vehicle, got {type(self.vehicle).__name__}")
        _raise(errors)
        _raise(_geometry_errors(self))
        # A design is accepted only if the solver can work with it (it checks the arms can
        # move the wheel at all), so no design, loaded or edited, fails every later solve.
        model(self)

    @property
    def side(self) -> int:
        """+1 for a left corner (outboard = +y), -1 for a right one."""
        return CORNERS[self.corner]

    @property
    def is_rear(self) -> bool:
        """True for a rear corner (a toe link fixed to the chassis instead of a rack)."""
        return self.corner.startswith("rear-")

    @property
    def axle(self) -> str:
        """``"front"`` or ``"rear"``."""
        return "rear" if self.is_rear else "front"

    @property
    def has_damper(self) -> bool:
        return self.damper_outer is not None

    @property
    def hardpoints(self) -> dict[str, Array]:
        """Name -> point ``(3,)`` (mm), the required points then the damper's if given."""
        names = POINT_NAMES + (DAMPER_POINT_NAMES if self.has_damper else ())
        return {n: getattr(self, n) for n in names}

    @property
    def spin_axis(self) -> Array:
        """Unit spin axis ``(3,)`` at the design position, pointing outboard."""
        a = self.spindle_point - self.wheel_center
        a = a / np.linalg.norm(a)
        return a if a[1] * self.side > 0.0 else -a


_REACH_REASON = "dws_nb.corner.design.MAX_HARDPOINT_DISTANCE_MM: no suspension reaches farther"


def _reach_errors(d: Design) -> list[str]:
    """Every hardpoint farther than :data:`MAX_HARDPOINT_DISTANCE_MM` from ``wheel_center``."""
    w = d.wheel_center
    if not isinstance(w, np.ndarray):  # already reported
        return []
    w = w.tolist()
    errors = []
    for key in POINT_NAMES + DAMPER_POINT_NAMES:
        p = getattr(d, key)
        if isinstance(p, np.ndarray) and key != "wheel_center":
            r = V.norm(V.SCALAR, V.sub(p.tolist(), w))
            if r > MAX_HARDPOINT_DISTANCE_MM:
                errors.append(f"hardpoints.{key}: {r:.6g} mm from wheel_center; at most {MAX_HARDPOINT_DISTANCE_MM:g} "
                              f"mm is accepted ({_REACH_REASON})")
    return errors


def _raise(errors: list[str]) -> None:
    if errors:
        raise ValueError("invalid design: " + "; ".join(errors))


_COORDINATE_REASON = "dws_nb.corner.design.MAX_COORDINATE_MM: no vehicle is larger"


def _number(value: Any, key: str, errors: list[str], limit: float = MAX_COORDINATE_MM,
            reason: str = _COORDINATE_REASON) -> float | None:
    """``value`` as a float through the number door (finite, within ``limit`` mm, or the
    door's default limit for other units), or None after recording why not."""
    if isinstance(value, np.ndarray) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or isinstance(value, (bool, np.bool_)):
        errors.append(f"{key}: must be a number, got {_short(value)}")
        return None
    try:
        return float(as_finite(value, f"{key}:", limit=limit, reason=reason))
    except ValueError as exc:
        errors.append(str(exc))
        return None


def _plain_point(value: Any) -> list[float] | None:
    """``value``'s coordinates when it is plainly a valid point (a float64 array ``(3,)``, or
    three Python floats or integers, each within :data:`MAX_COORDINATE_MM` and 0 or at least
    the door's smallest magnitude: a design edited or loaded from JSON), else None (the number
    door then decides, and words what is wrong)."""
    if isinstance(value, np.ndarray):
        if value.dtype != np.float64 or value.shape != (3,):
            return None
        items = value.tolist()
    elif isinstance(value, (list, tuple)) and len(value) == 3:
        items = list(value)
    else:
        return None
    for v in items:
        if (type(v) is not float and type(v) is not int) or not -MAX_COORDINATE_MM <= v <= MAX_COORDINATE_MM \
                or 0 < abs(v) < MIN_MAGNITUDE:
            return None
    return [float(v) for v in items]


def _point(value: Any, key: str, errors: list[str]) -> Array | None:
    """``value`` as a read-only float array ``(3,)``, or None after recording why not."""
    values = _plain_point(value)
    if values is None:
        if isinstance(value, np.ndarray):
            items = list(value.reshape(-1)) if value.shape == (3,) else None
        elif isinstance(value, (list, tuple)):
            items = list(value) if len(value) == 3 else None
        else:
            items = None
        if items is None:
            errors.append(f"{key}: must be three numbers [x, y, z] in mm, got {_short(value)}")
            return None
        sub: list[str] = []
        values = [_number(v, key, sub) for v in items]
        if sub:
            errors.append(f"{key}: must be three finite numbers [x, y, z] in mm, each within "
                          f"+/-{MAX_COORDINATE_MM:g} ({_COORDINATE_REASON}), got {_short(value)}")
            return None
    a = np.array(values, dtype=np.float64)
    a.setflags(write=False)
    return a


def _line_distance(p: V.Vec, a: V.Vec, b: V.Vec) -> float:
    """Distance of ``p`` from the line through ``a`` and ``b`` (``a != b``)."""
    k = V.unit(V.SCALAR, V.sub(b, a))
    q = V.sub(p, a)
    return V.norm(V.SCALAR, V.axpy(-V.dot(q, k), k, q))


def _geometry_errors(d: Design) -> list[str]:
    """Degenerate geometry at the design position, each naming its key."""
    hp = "hardpoints."
    errors: list[str] = []
    P = {key: getattr(d, key).tolist() for key in POINT_NAMES + (DAMPER_POINT_NAMES if d.has_damper else ())}
    dist = lambda a, b: V.norm(V.SCALAR, V.sub(P[a], P[b]))  # noqa: E731
    pairs = [
        ("uca_rear", "uca_front", "the upper arm's pivot axis is undefined (coincident pivots)"),
        ("lca_rear", "lca_front", "the lower arm's pivot axis is undefined (coincident pivots)"),
        ("uca_outer", "lca_outer", "the upright has zero length between its ball joints"),
        ("tie_outer", "tie_inner", "the tie rod has zero length"),
        ("spindle_point", "wheel_center", "the spin axis is undefined"),
    ]
    if d.has_damper:
        pairs.append(("damper_outer", "damper_chassis", "the damper has zero length"))
    for a, b, why in pairs:
        if dist(a, b) < MIN_LENGTH_MM:
            errors.append(f"{hp}{a}: coincides with {b} ({dist(a, b):.3g} mm apart): {why}")
    if errors:
        return errors
    for arm in ("uca", "lca"):
        front, rear, outer = (P[f"{arm}_{s}"] for s in ("front", "rear", "outer"))
        r = _line_distance(outer, front, rear)
        if r < MIN_LENGTH_MM:
            which = "upper" if arm == "uca" else "lower"
            errors.append(f"{hp}{arm}_outer: lies on the {which} arm's pivot axis ({arm}_front-{arm}_rear, "
                          f"{r:.3g} mm away): the arm has zero length")
    r_t = _line_distance(P["tie_outer"], P["lca_outer"], P["uca_outer"])
    if r_t < MIN_LENGTH_MM:
        errors.append(f"{hp}tie_outer: lies on the steering axis lca_outer-uca_outer ({r_t:.3g} mm away): "
                      "the tie rod cannot hold the upright's rotation about it")
    a = V.sub(P["spindle_point"], P["wheel_center"])
    if abs(a[1]) < MIN_SINE * V.norm(V.SCALAR, a):
        errors.append(f"{hp}spindle_point: the spin axis wheel_center->spindle_point has no lateral (y) "
                      "component, so outboard is undefined")
    if d.wheel_center[1] * d.side <= 0.0:
        sign = ">" if d.side > 0 else "<"
        errors.append(f"{hp}wheel_center: y must be {sign} 0 for a {d.corner} corner (y is left, the origin on "
                      f"the vehicle centreline), got {d.wheel_center[1]!r}")
    if errors:
        return errors
    # toggles at the design position: the assembly there would be ambiguous
    norm = lambda v: V.norm(V.SCALAR, v)  # noqa: E731
    k_u = V.unit(V.SCALAR, V.sub(P["uca_rear"], P["uca_front"]))
    t_u = V.cross(k_u, V.sub(P["uca_outer"], P["uca_front"]))
    e = V.sub(P["uca_outer"], P["lca_outer"])
    if abs(V.dot(t_u, e)) < MIN_SINE * norm(t_u) * norm(e):
        errors.append(f"{hp}uca_outer: the upper arm is at a toggle at the design position (its outer joint moves "
                      "perpendicular to the upright lca_outer->uca_outer), so the assembly is ambiguous")
    e_hat = V.unit(V.SCALAR, e)
    q = V.sub(P["tie_outer"], P["lca_outer"])
    t_t = V.cross(e_hat, V.axpy(-V.dot(q, e_hat), e_hat, q))
    rod = V.sub(P["tie_outer"], P["tie_inner"])
    if abs(V.dot(t_t, rod)) < MIN_SINE * norm(t_t) * norm(rod):
        errors.append(f"{hp}tie_inner: the tie rod is at a toggle at the design position (perpendicular to the "
                      "path of tie_outer about the steering axis), so the assembly is ambiguous")
    k_l = V.unit(V.SCALAR, V.sub(P["lca_rear"], P["lca_front"]))
    t_l = V.cross(k_l, V.sub(P["lca_outer"], P["lca_front"]))
    if abs(t_l[2]) < MIN_SINE * norm(t_l):
        errors.append(f"{hp}lca_outer: the lower arm's outer joint does not move vertically at the design position "
                      "(the arm is vertical), so wheel travel cannot drive it")
    return errors


# --------------------------------------------------------------------------------------
# JSON
# --------------------------------------------------------------------------------------


def design_from_dict(data: Any, source: str = "design") -> Design:
    """Validate a parsed JSON object (the format of CONVENTIONS.md) into a :class:`Design`.

    Every structural problem is collected and raised as one ``ValueError`` naming each
    key; ``source`` (a file name) starts the message.
    """
    errors: list[str] = []
    if not isinstance(data, Mapping):
        raise ValueError(f"{source}: a design must be a JSON object, got {type(data).__name__}")
    for key in data:
        if key not in _TOP_KEYS:
            errors.append(f"{key}: unknown key (allowed: {', '.join(_TOP_KEYS)})")
    for key in _REQUIRED_TOP:
        if key not in data:
            errors.append(f"{key}: missing")
    if "units" in data and data["units"] != UNITS:
        errors.append(f"units: must be {UNITS!r}, got {_short(data['units'])}")
    if "axes" in data and data["axes"] != AXES:
        errors.append(f"axes: must be {AXES!r} (x forward, y left, z up), got {_short(data['axes'])}")
    if "corner" in data and (not isinstance(data["corner"], str) or data["corner"] not in CORNERS):
        errors.append(f"corner: must be one of {', '.join(map(repr, CORNERS))}, got {_short(data['corner'])}")
    if data.get("damper_outer_on") is not None and not isinstance(data["damper_outer_on"], str):
        errors.append(f"damper_outer_on: must be one of {', '.join(map(repr, DAMPER_BODIES))}, got "
                      f"{_short(data['damper_outer_on'])}")
    points = data.get("hardpoints", {})
    if not isinstance(points, Mapping):
        errors.append(f"hardpoints: must be an object of name -> [x, y, z], got {_short(points)}")
        points = {}
    unknown_keys("hardpoints", points, POINT_NAMES + DAMPER_POINT_NAMES, errors, "unknown point")
    if "hardpoints" in data:
        for key in POINT_NAMES:
            if key not in points:
                errors.append(f"hardpoints.{key}: missing")
    tire = data.get("tire", {})
    if not isinstance(tire, Mapping):
        errors.append(f"tire: must be an object like {{\"loaded_radius\": 279.4}}, got {_short(tire)}")
        tire = {}
    unknown_keys("tire", tire, _TIRE_KEYS, errors)
    if "tire" in data and "loaded_radius" not in tire:
        errors.append("tire.loaded_radius: missing")
    vehicle = data.get("vehicle", {})
    if not isinstance(vehicle, Mapping):
        errors.append(f"vehicle: must be an object, got {_short(vehicle)}")
        vehicle = {}
    unknown_keys("vehicle", vehicle, _VEHICLE_KEYS, errors)
    if "name" in data and not isinstance(data["name"], str):
        errors.append(f"name: must be a string, got {_short(data['name'])}")
    if errors:
        raise ValueError(f"{source}: " + "; ".join(errors))
    try:
        design = Design(
            name=data.get("name", ""),
            corner=data["corner"],
            **{k: points[k] for k in POINT_NAMES},
            **{k: points.get(k) for k in DAMPER_POINT_NAMES},
            damper_outer_on=data.get("damper_outer_on"),
            loaded_radius=tire["loaded_radius"],
            vehicle=Vehicle(**{k: vehicle[k] for k in _VEHICLE_KEYS if k in vehicle}),
        )
    except ValueError as exc:
        raise ValueError(f"{source}: {str(exc).removeprefix('invalid design: ')}") from None
    return design


def design_from_json(text: str, source: str = "design") -> Design:
    """Parse (:func:`dws_nb.jsonfile.parse_json_text`: size, depth, BOM, duplicate keys) and validate a
    design file's text."""
    return design_from_dict(parse_json_text(text, source), source=source)


def design_to_dict(design: Design) -> dict:
    """The JSON object of CONVENTIONS.md for ``design`` (floats kept exactly)."""
    out: dict[str, Any] = {"name": design.name, "units": UNITS, "axes": AXES, "corner": design.corner,
                           "hardpoints": {n: [float(c) for c in p] for n, p in design.hardpoints.items()}}
    if design.has_damper:
        out["damper_outer_on"] = design.damper_outer_on
    out["tire"] = {"loaded_radius": design.loaded_radius}
    vehicle = {k: getattr(design.vehicle, k) for k in _VEHICLE_KEYS if getattr(design.vehicle, k) is not None}
    if vehicle:
        out["vehicle"] = vehicle
    return out


def design_json(design: Design) -> str:
    """The design file's text: JSON, one hardpoint per line, floats in shortest round-trip form."""
    data = design_to_dict(design)
    lines = ["{"]
    items = list(data.items())
    for i, (key, value) in enumerate(items):
        comma = "," if i < len(items) - 1 else ""
        if key == "hardpoints":
            lines.append('  "hardpoints": {')
            points = list(value.items())
            for j, (name, p) in enumerate(points):
                lines.append(f"    {json.dumps(name)}: {json.dumps(p, allow_nan=False)}"
                             + ("," if j < len(points) - 1 else ""))
            lines.append("  }" + comma)
        else:
            lines.append(f"  {json.dumps(key)}: {json.dumps(value, allow_nan=False)}{comma}")
    return "\n".join(lines + ["}"]) + "\n"


def load_design(path: str | os.PathLike) -> Design:
    """Read (:func:`read_text_file`), parse and validate a design file; raise ``ValueError``
    naming the key and the problem (``OSError`` if the file cannot be read)."""
    return design_from_json(read_text_file(path), source=str(Path(path)))


#: Permissions of a newly saved design file (mkstemp's own are owner-only).
NEW_FILE_MODE = 0o644


def save_design(design: Design, path: str | os.PathLike) -> None:
    """Write ``design`` as JSON atomically: a temporary file in the same folder, then
    ``os.replace``, so the target is either the old file or the complete new one."""
    if not isinstance(design, Design):
        raise ValueError(f"design must be a Design, got {type(design).__name__}")
    p = Path(path)
    text = design_json(design)
    try:
        mode = p.stat().st_mode & 0o777  # keep an existing file's permissions
    except FileNotFoundError:
        mode = NEW_FILE_MODE
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def mirror(design: Design) -> Design:
    """The same corner on the other side: y -> -y for every point, left <-> right."""
    flip = np.array([1.0, -1.0, 1.0])
    other = f"{design.axle}-{'right' if design.side > 0 else 'left'}"
    pts = {n: p * flip for n, p in design.hardpoints.items()}
    return dataclasses.replace(design, corner=other, **pts)


# --------------------------------------------------------------------------------------
# Presets (package data)
# --------------------------------------------------------------------------------------


def preset_path(name: str):
    """The shipped file of preset ``name`` (a ``Traversable``); ``ValueError`` if unknown."""
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; the presets are: {', '.join(PRESETS)}")
    return resources.files("dws_nb.corner") / "presets" / f"{name}.json"


@lru_cache(maxsize=None)
def load_preset(name: str) -> Design:
    """A shipped design by name (see :data:`PRESETS` and docs/PRESETS.md)."""
    f = preset_path(name)
    data = json.loads(f.read_text(encoding="utf-8"), object_pairs_hook=pairs_no_duplicates)
    return design_from_dict(data, source=f"preset {name}")
