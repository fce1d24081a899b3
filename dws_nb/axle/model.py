"""The axle value: a left and a right corner, the vehicle data, the axle file format, presets.

An axle (ISO 8855: x forward, y left, z up; mm) is a ``front-left`` and a ``front-right``
corner (a steered axle: one rack moves both ``tie_inner`` points by the same +y
displacement) or a ``rear-left`` and a ``rear-right`` one (toe links fixed to the
chassis, not steered).  The right corner is the mirror (y -> -y) of the left unless it is
given, so asymmetric axles work.  The vehicle data the axle outputs need (wheelbase,
cg height, brake and drive fractions) is the car's: given on the axle, it replaces those
keys of both corners' own ``vehicle`` (each corner keeps its spring rate).

Axle file (JSON, the style of the design file of CONVENTIONS.md)::

    {
      "name": "FS front axle",
      "units": "mm", "axes": "ISO8855",
      "left": "fs_front",                  (a corner preset's name,)
      "right": "my_right_corner.json",      (a design file, relative to the axle file,)
                                            (or an embedded design object; no "right": the mirror)
      "vehicle": {"wheelbase": 1550.0, "cg_height": 300.0, "front_brake_fraction": 0.65,
                  "rear_drive_fraction": 1.0}
    }

Every problem is reported at once as one ``ValueError`` naming its key (``left``,
``vehicle.cg_height``, ...), and loading never half-applies a file.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property, lru_cache
from importlib import resources
import os
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..corner import design as D
from ..geometry import short_repr
from ..jsonfile import parse_json_text, read_text_file, unknown_keys
from ..corner.design import Design, Vehicle
from ..corner.metrics import design_metrics
from ..corner.solve import solve

__all__ = ["Axle", "axle", "axle_from_dict", "axle_from_json", "load_axle", "load_axle_preset", "axle_to_dict",
           "AXLE_PRESETS", "AXLE_VEHICLE_KEYS"]

#: The car's data an axle carries (the corner's ``vehicle`` keys except the spring rate).
AXLE_VEHICLE_KEYS: tuple[str, ...] = ("wheelbase", "cg_height", "front_brake_fraction", "rear_drive_fraction")
_TOP_KEYS = ("name", "units", "axes", "left", "right", "vehicle")
#: Shipped axles (``dws_nb/axle/presets/NAME.json``).
AXLE_PRESETS: tuple[str, ...] = ("fs_front_axle", "car_sla_front_axle", "paper_baseline_axle", "fs_rear_axle")
#: The heave, roll and rack ranges each preset is checked to assemble over everywhere
#: (tests/test_axle_sweep.py; docs/PRESETS.md).
AXLE_PRESET_RANGES: Mapping[str, Mapping[str, tuple[float, float]]] = {
    "fs_front_axle": {"heave_mm": (-20.0, 20.0), "roll_deg": (-2.0, 2.0), "rack_mm": (-25.0, 25.0)},
    "car_sla_front_axle": {"heave_mm": (-50.0, 50.0), "roll_deg": (-4.0, 4.0), "rack_mm": (-60.0, 60.0)},
    "paper_baseline_axle": {"heave_mm": (-20.0, 20.0), "roll_deg": (-3.0, 3.0), "rack_mm": (-10.0, 10.0)},
    "fs_rear_axle": {"heave_mm": (-20.0, 20.0), "roll_deg": (-2.0, 2.0), "rack_mm": (0.0, 0.0)},
}


@dataclass(frozen=True, eq=False, kw_only=True)
class Axle:
    """A left and a right corner on one axle, with the car's data.

    Attributes
    ----------
    name : str
    left, right : :class:`~dws_nb.corner.design.Design`, a ``*-left`` and a ``*-right``
        corner of the same axle (both front or both rear), each carrying the axle's
        vehicle data.
    vehicle : :class:`~dws_nb.corner.design.Vehicle`, the car's data the axle outputs use
        (no spring rate: that is per corner).

    Build one with :func:`axle`; the constructor validates like a design (``ValueError``
    naming the field and the problem).
    """

    name: str = ""
    left: Design
    right: Design
    vehicle: Vehicle = dataclasses.field(default_factory=Vehicle)

    def __post_init__(self) -> None:
        errors: list[str] = []
        if not isinstance(self.name, str):
            errors.append(f"name: must be a string, got {self.name!r}")
        for key, side in (("left", 1), ("right", -1)):
            d = getattr(self, key)
            if not isinstance(d, Design):
                errors.append(f"{key}: must be a Design, got {type(d).__name__}")
            elif d.side != side:
                errors.append(f"{key}: must be a {key} corner (front-{key} or rear-{key}), got {d.corner!r}")
        if not isinstance(self.vehicle, Vehicle):
            errors.append(f"vehicle: must be a Vehicle, got {type(self.vehicle).__name__}")
        elif self.vehicle.spring_rate_n_per_mm is not None:
            errors.append("vehicle.spring_rate_n_per_mm: a spring rate belongs to each corner, not to the axle")
        if not errors and self.left.axle != self.right.axle:
            errors.append(f"right: a {self.right.corner} corner cannot share an axle with a {self.left.corner} one")
        if errors:
            raise ValueError("invalid axle: " + "; ".join(errors))

    @property
    def position(self) -> str:
        """``"front"`` or ``"rear"``."""
        return self.left.axle

    @property
    def steered(self) -> bool:
        """True for a front axle: one rack moves both ``tie_inner`` points along +y."""
        return not self.left.is_rear

    @property
    def corners(self) -> tuple[Design, Design]:
        return self.left, self.right

    @cached_property
    def design_contact_patches(self) -> np.ndarray:
        """``(2, 3)`` mm: the left and the right contact patch at the design position."""
        return np.array([solve(d).contact_patch for d in self.corners])

    @cached_property
    def design_toe_deg(self) -> tuple[float, float]:
        """The left and the right wheel's toe at the design position (deg), straight ahead."""
        return tuple(float(design_metrics(d)["toe_deg"]) for d in self.corners)

    @property
    def track_mm(self) -> float:
        """Design track: front-view (YZ) distance between the two contact patches (mm)."""
        c = self.design_contact_patches
        return float(np.hypot(c[0, 1] - c[1, 1], c[0, 2] - c[1, 2]))


def _with_vehicle(design: Design, vehicle: Vehicle, given: tuple[str, ...]) -> Design:
    """``design`` with the axle's vehicle keys ``given`` in place of its own."""
    if not given:
        return design
    return dataclasses.replace(design, vehicle=dataclasses.replace(design.vehicle, **{k: getattr(vehicle, k) for k in given}))


def axle(left: Design, right: Design | None = None, *, name: str | None = None, wheelbase: float | None = None,
         cg_height: float | None = None, front_brake_fraction: float | None = None,
         rear_drive_fraction: float | None = None) -> Axle:
    """An axle of ``left`` and ``right`` (default: the mirror of ``left``).

    Parameters
    ----------
    left : Design, a ``front-left`` or ``rear-left`` corner.
    right : Design or None, a ``*-right`` corner of the same axle; None mirrors ``left``.
    name : str, default ``left``'s name with " axle".
    wheelbase, cg_height : mm, > 0.  front_brake_fraction, rear_drive_fraction : in [0, 1].
        The car's data; given, they replace those keys of both corners' ``vehicle``; not
        given, the left corner's values are the axle's (and the right keeps its own).

    Raises
    ------
    ValueError
        A corner of the wrong side or axle, or a bad vehicle value, naming it.
    """
    if not isinstance(left, Design):
        raise ValueError(f"left must be a dws_nb Design, got {type(left).__name__}")
    if right is None:
        right = D.mirror(left)
    given = {k: v for k, v in (("wheelbase", wheelbase), ("cg_height", cg_height),
                               ("front_brake_fraction", front_brake_fraction),
                               ("rear_drive_fraction", rear_drive_fraction)) if v is not None}
    vehicle = Vehicle(**given)
    if isinstance(right, Design):
        right = _with_vehicle(right, vehicle, tuple(given))
    left = _with_vehicle(left, vehicle, tuple(given))
    car = Vehicle(**{k: getattr(left.vehicle, k) for k in AXLE_VEHICLE_KEYS})
    return Axle(name=f"{left.name} axle" if name is None else name, left=left, right=right, vehicle=car)


# --------------------------------------------------------------------------------------
# The axle file
# --------------------------------------------------------------------------------------


def _corner(value: Any, key: str, base: Path | None, errors: list[str]) -> Design | None:
    """A corner given as an embedded design object, a corner preset's name, or a design
    file's path (``.json``, relative to ``base``); None after recording why not."""
    try:
        if isinstance(value, Mapping):
            return D.design_from_dict(value, source=key)
        if isinstance(value, str) and value.endswith(".json"):
            path = Path(value) if base is None else base / value
            try:
                return D.load_design(path)
            except OSError as exc:
                errors.append(f"{key}: cannot read design file {str(path)!r}: {exc.strerror or exc}")
                return None
        if isinstance(value, str):
            return D.load_preset(value)
    except ValueError as exc:
        errors.append(f"{key}: {exc}" if not str(exc).startswith(f"{key}:") else str(exc))
        return None
    errors.append(f"{key}: must be a design object, a corner preset's name ({', '.join(D.PRESETS)}) or a design "
                  f"file's path ending in .json, got {short_repr(value)}")
    return None


def axle_from_dict(data: Any, source: str = "axle", base: str | os.PathLike | None = None) -> Axle:
    """Validate a parsed axle file (see the module docstring) into an :class:`Axle`.

    ``base`` is the folder design-file paths are relative to (the axle file's); every
    problem is collected and raised as one ``ValueError`` starting with ``source``.
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"{source}: an axle must be a JSON object, got {type(data).__name__}")
    errors: list[str] = []
    unknown_keys("axle", data, _TOP_KEYS, errors)
    errors = [e.removeprefix("axle.") for e in errors]
    if "units" in data and data["units"] != D.UNITS:
        errors.append(f"units: must be {D.UNITS!r}, got {data['units']!r}")
    if "axes" in data and data["axes"] != D.AXES:
        errors.append(f"axes: must be {D.AXES!r} (x forward, y left, z up), got {data['axes']!r}")
    for key in ("units", "axes", "left"):
        if key not in data:
            errors.append(f"{key}: missing")
    if "name" in data and not isinstance(data["name"], str):
        errors.append(f"name: must be a string, got {short_repr(data['name'])}")
    vehicle = data.get("vehicle", {})
    if not isinstance(vehicle, Mapping):
        errors.append(f"vehicle: must be an object, got {short_repr(vehicle)}")
        vehicle = {}
    unknown_keys("vehicle", vehicle, AXLE_VEHICLE_KEYS, errors)
    try:
        Vehicle(**{k: vehicle[k] for k in AXLE_VEHICLE_KEYS if k in vehicle})
    except ValueError as exc:
        errors.append(str(exc).removeprefix("invalid design: "))
    folder = None if base is None else Path(base)
    left = _corner(data["left"], "left", folder, errors) if "left" in data else None
    right = _corner(data["right"], "right", folder, errors) if "right" in data else None
    if errors:
        raise ValueError(f"{source}: " + "; ".join(errors))
    try:
        return axle(left, right, name=data.get("name"), **{k: vehicle[k] for k in AXLE_VEHICLE_KEYS if k in vehicle})
    except ValueError as exc:
        raise ValueError(f"{source}: {str(exc).removeprefix('invalid axle: ')}") from None


def axle_from_json(text: str, source: str = "axle", base: str | os.PathLike | None = None) -> Axle:
    """Parse (with the design files' limits, :func:`dws_nb.jsonfile.parse_json_text`)
    and validate an axle file's text."""
    return axle_from_dict(parse_json_text(text, source, "axle file"), source=source, base=base)


def load_axle(path: str | os.PathLike) -> Axle:
    """Read (a regular file only, as design files), parse and validate an axle file; design
    files it names are read relative to its folder.  ``ValueError`` names the key and the
    problem (``OSError`` if the file cannot be read)."""
    p = Path(path)
    return axle_from_json(read_text_file(p, "axle"), source=str(p), base=p.parent)


def axle_to_dict(ax: Axle) -> dict:
    """The axle file's object for ``ax``, both corners embedded (floats kept exactly)."""
    out: dict[str, Any] = {"name": ax.name, "units": D.UNITS, "axes": D.AXES,
                           "left": D.design_to_dict(ax.left), "right": D.design_to_dict(ax.right)}
    vehicle = {k: getattr(ax.vehicle, k) for k in AXLE_VEHICLE_KEYS if getattr(ax.vehicle, k) is not None}
    if vehicle:
        out["vehicle"] = vehicle
    return out


@lru_cache(maxsize=None)
def load_axle_preset(name: str) -> Axle:
    """A shipped axle by name (see :data:`AXLE_PRESETS` and docs/PRESETS.md)."""
    if name not in AXLE_PRESETS:
        raise ValueError(f"unknown axle preset {name!r}; the axle presets are: {', '.join(AXLE_PRESETS)}")
    f = resources.files("dws_nb.axle") / "presets" / f"{name}.json"
    return axle_from_json(f.read_text(encoding="utf-8"), source=f"axle preset {name}")
