"""Sensitivities: how much each output moves per mm of each hardpoint coordinate.

``S = sensitivity(design, travel_mm, rack_mm)`` solves the corner exactly at the poses
and differentiates every output of CONVENTIONS.md (values and gains) with respect to
every coordinate of every hardpoint, analytically (:mod:`dws_nb.corner.tangents`: forward
mode over the closed form and the implicit function theorem for the travel).
``S["camber_deg"]["tie_inner"]`` is an array ``S + (3,)``: d camber / d tie_inner_x, _y,
_z, in deg per mm, at fixed travel and rack (see CONVENTIONS.md, "Sensitivities").
:meth:`Sensitivity.table` gives the tidy table (one row per pose, output, point and axis)
with the CSV and JSON export of :class:`~dws_nb.corner.sweep.SweepTable`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import metrics as M
from .design import Design
from .solve import inputs, solve
from .sweep import SweepTable, _axis
from .result import message_at
from .tangents import coordinates, derivatives
from .._status import STATUS_INFEASIBLE
from ..geometry import as_finite

Array = NDArray[np.float64]

__all__ = ["Sensitivity", "sensitivity", "AXES", "MAX_POSES"]

#: The axes of a hardpoint's coordinates (ISO 8855).
AXES: tuple[str, ...] = ("x", "y", "z")
#: The most poses one call may differentiate (each carries up to 37 tangent directions).
MAX_POSES = 1_000_000


@dataclass(frozen=True, eq=False)
class Sensitivity(Mapping):
    """What :func:`sensitivity` returns: output key -> {point name -> array ``S + (3,)``}.

    Attributes
    ----------
    design : the differentiated :class:`~dws_nb.corner.design.Design`.
    travel_mm, rack_mm : arrays ``S``, the poses (mm).
    metrics : :class:`~dws_nb.corner.metrics.Metrics`, the outputs themselves at the poses.
    points : the hardpoints, in order.
    reasons : output key -> why it (and so its derivatives) is NaN somewhere.
    status : array ``S`` of ``"ok"`` / ``"infeasible"`` / ``"singular"``; message: why, per pose.
    """

    design: Design
    travel_mm: Array
    rack_mm: Array
    metrics: M.Metrics
    points: tuple[str, ...]
    _derivs: dict = field(repr=False)
    _pose: object = field(repr=False)

    def __getitem__(self, key: str) -> dict[str, Array]:
        if key not in self._derivs:
            raise KeyError(f"{key!r} is not an output of this design; the outputs are: {', '.join(self._derivs)}")
        d = self._derivs[key]
        return {name: np.moveaxis(d[i], 0, -1) for i, name in enumerate(self.points)}

    def __iter__(self) -> Iterator[str]:
        return iter(self._derivs)

    def __len__(self) -> int:
        return len(self._derivs)

    @property
    def shape(self) -> tuple[int, ...]:
        return self._pose.shape

    @property
    def status(self):
        return self._pose.status

    @property
    def message(self):
        return self._pose.message

    @property
    def reasons(self) -> dict[str, str]:
        return self.metrics.reasons

    def matrix(self, key: str) -> Array:
        """d(``key``)/d(every coordinate): ``S + (n_points, 3)`` (points in :attr:`points` order)."""
        self[key]  # the error for an unknown key
        return np.moveaxis(self._derivs[key], (0, 1), (-2, -1))

    def ranked(self, key: str, index: tuple = (), n: int | None = 10) -> list[tuple[str, str, float]]:
        """The coordinates with the largest effect of a 1 mm move on ``key`` at pose ``index``:
        ``(point, axis, derivative)``, by decreasing magnitude (NaN last), at most ``n``."""
        mat = np.asarray(self.matrix(key)[index], dtype=np.float64)
        if mat.shape != (len(self.points), 3):
            raise ValueError(f"index must pick one pose of shape {self.shape}, got {index!r}")
        flat = mat.reshape(-1)
        order = np.argsort(-np.where(np.isnan(flat), -np.inf, np.abs(flat)), kind="stable")
        rows = [(self.points[i // 3], AXES[i % 3], float(flat[i])) for i in order]
        return rows if n is None else rows[:n]

    def table(self, outputs: Sequence[str] | None = None, points: Sequence[str] | None = None) -> SweepTable:
        """The tidy table: one row per (pose, output, point, axis), pose-major.

        Columns ``travel_mm``, ``rack_mm``, ``output``, ``unit`` (of the derivative: the
        output's unit per mm), ``point``, ``axis``, ``value``, ``message`` (why the value is
        undefined, '' otherwise).  ``outputs``/``points`` restrict the rows (default all).
        Export with its ``to_csv()`` / ``to_json()`` (NaN -> empty / null).
        """
        outputs = list(self) if outputs is None else [self._check(k, list(self), "output") for k in outputs]
        points = list(self.points) if points is None else [self._check(p, self.points, "point") for p in points]
        pi = [self.points.index(p) for p in points]
        n_pose = int(np.prod(self.shape, dtype=np.int64))
        # value[pose, output, point, axis]
        vals = np.stack([self._derivs[k][pi].reshape(len(pi), 3, n_pose) for k in outputs], axis=0)
        vals = np.moveaxis(vals, -1, 0)
        per = len(outputs) * len(points) * 3
        reasons = self.reasons
        codes = np.asarray(self._pose.status_code).reshape(-1)
        flags = np.broadcast_to(np.asarray(self.metrics.flags), self.shape).reshape(-1)
        notes = []
        for j in range(n_pose):
            msg = self._pose.message if not self.shape else None
            for k in outputs:
                if codes[j] == STATUS_INFEASIBLE:
                    msg = msg or message_at(self._pose, np.unravel_index(j, self.shape))
                    notes.append(msg)
                else:
                    notes.append(_why(int(flags[j]), k))
        note = np.repeat(np.array(notes, dtype=object), len(points) * 3)
        vflat = vals.reshape(-1)
        cols = {
            "travel_mm": np.repeat(np.broadcast_to(self.travel_mm, self.shape).reshape(-1), per),
            "rack_mm": np.repeat(np.broadcast_to(self.rack_mm, self.shape).reshape(-1), per),
            "output": np.tile(np.repeat(np.array(outputs, dtype=object), len(points) * 3), n_pose),
            "unit": np.tile(np.repeat(np.array([f"{M.UNITS[k]}/mm" for k in outputs], dtype=object),
                                      len(points) * 3), n_pose),
            "point": np.tile(np.repeat(np.array(points, dtype=object), 3), n_pose * len(outputs)),
            "axis": np.tile(np.array(AXES, dtype=object), n_pose * len(outputs) * len(points)),
            "value": vflat,
            "message": np.where(np.isnan(vflat), note, ""),
        }
        return SweepTable(self.design, cols, [], {k: reasons[k] for k in outputs if k in reasons})

    @staticmethod
    def _check(name, allowed, what: str) -> str:
        if name not in allowed:
            raise ValueError(f"unknown {what} {name!r}; the {what}s are: {', '.join(allowed)}")
        return name


def _why(bits: int, key: str) -> str:
    """Why output ``key`` is NaN on an assembled pose with reason bits ``bits`` ('' if it is not)."""
    for bit, (text, keys) in M.REASONS.items():
        if bits & bit and key in keys:
            return text
    return ""


def sensitivity(design: Design, travel_mm: ArrayLike = 0.0, rack_mm: ArrayLike = 0.0, *,
                grid: bool = False) -> Sensitivity:
    """Exact derivatives of every output with respect to every hardpoint coordinate.

    Parameters
    ----------
    design : Design
    travel_mm, rack_mm : float or array (mm)
        The poses: wheel-centre travel (+ = bump) and rack (+ = towards +y), held fixed
        while a coordinate moves.  With ``grid=False`` (default) they broadcast together
        to the poses' shape ``S``, as in :func:`dws_nb.corner.solve.solve`; with
        ``grid=True`` (1-D sequences) every combination, ``S = (len(rack), len(travel))``,
        rack-major like :func:`dws_nb.sweep`'s rows.

    Returns
    -------
    Sensitivity
        ``S[key][point]``: array ``S + (3,)``, d(output ``key``)/d(point's x, y, z) in the
        output's unit per mm (deg/mm, mm/mm, (deg/mm)/mm for a gain ...), for every key of
        :func:`dws_nb.corner.metrics.output_keys` and every point of ``design.hardpoints``
        (zero where a point cannot affect an output, e.g. a damper point on camber).
        NaN where the output is undefined (``S.reasons``) or the pose does not assemble
        (``S.message``).

    Raises
    ------
    ValueError
        ``design`` is not a Design, or the poses are not finite numbers, do not broadcast,
        or exceed :data:`MAX_POSES`.
    """
    if not isinstance(design, Design):
        raise ValueError(f"design must be a dws_nb Design, got {type(design).__name__}")
    t, r = as_finite(travel_mm, "travel_mm"), as_finite(rack_mm, "rack_mm")
    if grid:
        t, r = _axis(t, "travel_mm"), _axis(r, "rack_mm")
        t, r = np.meshgrid(t, r)
    t, r, shape = inputs(t, r)
    n = int(np.prod(shape, dtype=np.int64))
    if n > MAX_POSES:
        raise ValueError(f"{n} poses requested; at most {MAX_POSES} are allowed per call")
    t, r = np.broadcast_to(t, shape).copy(), np.broadcast_to(r, shape).copy()
    pose = solve(design, t, r)
    if shape == ():
        t, r = float(t), float(r)
    met, der = derivatives(pose)
    return Sensitivity(design=design, travel_mm=np.asarray(t), rack_mm=np.asarray(r), metrics=met,
                       points=coordinates(design), _derivs=der, _pose=pose)
