"""Sweeps of a hardpoint design into one table of named columns; CSV and JSON export.

:func:`sweep` solves the corner (:mod:`dws_nb.corner.solve`) over travel, rack, or a travel x
rack grid and computes every output (:mod:`dws_nb.corner.metrics`).  The result is a
:class:`SweepTable`: a mapping of column name -> numpy array, the columns being
``travel_mm``, ``rack_mm``, ``status``, then the outputs under the keys of CONVENTIONS.md
(the unit in the name), optionally the solved points, and last ``message`` (why a row
is infeasible or singular, or which outputs are undefined on it and why; '' otherwise,
built on first use).  In CSV the header is the keys and NaN is empty; in JSON the table
is a list of row objects and NaN is ``null``.
"""

from __future__ import annotations

import json
import math
from typing import Iterator, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import metrics as M
from .._status import STATUS_NAMES, STATUS_OK
from ..geometry import MAX_ELEMENTS, as_finite
from .design import Design
from .model import CHUNK, model
from .result import message_at
from .solve import inputs, solve_flat

Array = NDArray[np.float64]

__all__ = ["SweepTable", "sweep", "csv_text", "MAX_ROWS"]

#: The most rows one sweep may have: the number door's element limit.
MAX_ROWS = MAX_ELEMENTS
#: Rows solved and measured per block (cache-sized, see dws_nb.corner.model.CHUNK).
BLOCK = CHUNK


class SweepTable(Mapping):
    """Columns of one sweep: name -> array ``(n_rows,)``; see the module docstring.

    ``design`` is the swept design, ``reasons`` maps each output that is NaN on some
    assembled row to why.
    """

    def __init__(self, design: Design, columns: dict[str, np.ndarray], blocks: list, reasons: dict[str, str]):
        self.design = design
        self._columns = columns
        self._blocks = blocks  # (start, CornerPose, Metrics) per solved block
        self.reasons = reasons

    def __getitem__(self, key: str) -> np.ndarray:
        if key == "message" and key not in self._columns:
            self._columns["message"] = np.array(self._messages(), dtype=object)
        return self._columns[key]

    def __iter__(self) -> Iterator[str]:
        yield from (k for k in self._columns if k != "message")
        yield "message"

    def __len__(self) -> int:
        return len(self._columns) + ("message" not in self._columns)

    @property
    def n_rows(self) -> int:
        return int(self._columns["travel_mm"].shape[0])

    def __repr__(self) -> str:
        return f"SweepTable({self.design.name!r}, {self.n_rows} rows, columns {list(self)})"

    def _messages(self) -> list[str]:
        out: list[str] = []
        for start, pose, met in self._blocks:
            codes = np.asarray(pose.status_code)
            flags = np.asarray(met.flags)
            block = [""] * codes.shape[0]  # an ok row with every output defined says nothing
            for j in np.flatnonzero((codes != STATUS_OK) | (flags != 0)).tolist():
                parts = []
                if codes[j] != STATUS_OK:
                    parts.append(message_at(pose, (j,)))
                note = M._note(int(flags[j]), met.data)
                if note:
                    parts.append(note)
                block[j] = "; ".join(parts)
            out += block
        return out

    def rows(self) -> list[dict]:
        """The table as row objects: key -> float (None where NaN), str for status/message."""
        keys = list(self)
        cols = [self[k] for k in keys]
        out = []
        for i in range(self.n_rows):
            row = {}
            for k, c in zip(keys, cols):
                v = c[i]
                row[k] = v if isinstance(v, str) else json_number(v)
            out.append(row)
        return out

    def to_json(self, indent: int | None = None) -> str:
        """A JSON list of row objects (NaN -> null)."""
        return json.dumps(self.rows(), indent=indent, allow_nan=False)

    def to_csv(self, header: bool = True) -> str:
        """CSV with the keys as header (unless ``header`` is False); NaN is empty; floats in
        shortest round-trip form."""
        return csv_text({k: self[k] for k in self}, header)


def csv_text(columns: Mapping[str, np.ndarray], header: bool = True) -> str:
    """CSV of named columns, each an array ``(n_rows,)``: the names as header (unless
    ``header`` is False), floats in shortest round-trip form (``repr``), NaN and infinities
    empty, other values as ``str``, quoted as :mod:`csv` does (only where needed).

    A column of one repeated value is formatted once, and rows are joined directly rather
    than through :mod:`csv` (three times faster; the quoting rule is the same).
    """
    cells = [_csv_cells(np.asarray(c)) for c in columns.values()]
    lines = [",".join(map(_csv_quote, columns))] if header else []
    lines += map(",".join, zip(*cells))
    return "\n".join(lines) + "\n" if lines else ""


def _csv_cells(c: np.ndarray) -> list[str]:
    n = c.shape[0]
    if c.dtype.kind == "f":
        c = np.ascontiguousarray(c, dtype=np.float64)
        bits = c.view(np.int64)
        if n and (bits == bits[0]).all():  # one value (bit for bit: -0.0 is not 0.0)
            v = float(c[0])
            return [repr(v) if math.isfinite(v) else ""] * n
        cells = list(map(repr, c.tolist()))
        for i in np.flatnonzero(~np.isfinite(c)).tolist():
            cells[i] = ""
        return cells
    cells = list(map(str, c.tolist()))
    return list(map(_csv_quote, cells)) if c.dtype.kind in "OUS" else cells


_CSV_SPECIAL = frozenset(',"\r\n')


def _csv_quote(s: str) -> str:
    """``s`` as one CSV field: quoted (quotes doubled) if it holds a comma, quote or line break."""
    return '"' + s.replace('"', '""') + '"' if not _CSV_SPECIAL.isdisjoint(s) else s


def json_number(x) -> float | None:
    """A float for JSON: ``None`` (null) where undefined, and no ``-0.0``."""
    x = float(x)
    return x + 0.0 if math.isfinite(x) else None


def _axis(a: np.ndarray, name: str) -> np.ndarray:
    if a.ndim > 1:
        raise ValueError(f"{name} must be a number or a 1-D sequence of numbers (mm) for a grid, got shape {a.shape}")
    return a.reshape(-1)


def sweep(design: Design, travel_mm: ArrayLike = 0.0, rack_mm: ArrayLike = 0.0, *, grid: bool = True,
          include_points: bool = False) -> SweepTable:
    """Solve ``design`` over travel and rack and tabulate every output.

    Parameters
    ----------
    design : Design
    travel_mm, rack_mm : float or 1-D sequence (mm)
        Wheel-centre travel (+ = bump) and rack displacement (+ = towards +y).  With
        ``grid=True`` (default) every combination is solved, rack-major: the rows are
        ``len(rack_mm)`` blocks, each the whole travel sweep at one rack value.  With
        ``grid=False`` the two broadcast element by element (any shapes), flattened.
    include_points : bool
        Also tabulate every solved hardpoint as ``<name>_x_mm``, ``_y_mm``, ``_z_mm``.

    Returns
    -------
    SweepTable
        ``travel_mm``, ``rack_mm``, ``status``, the outputs of :func:`dws_nb.corner.metrics.output_keys`
        (CONVENTIONS keys and signs), the points if asked, ``message``.
    """
    if not isinstance(design, Design):
        raise ValueError(f"design must be a dws_nb Design, got {type(design).__name__}")
    t, r = as_finite(travel_mm, "travel_mm"), as_finite(rack_mm, "rack_mm")
    if grid:
        t, r = _axis(t, "travel_mm"), _axis(r, "rack_mm")
        n = t.size * r.size
        if n > MAX_ROWS:
            raise ValueError(f"the sweep would have {n} rows; at most {MAX_ROWS} are allowed")
        tf = np.tile(t, r.size)
        rf = np.repeat(r, t.size)
    else:
        t, r, shape = inputs(t, r)
        n = int(np.prod(shape))
        if n > MAX_ROWS:
            raise ValueError(f"the sweep would have {n} rows; at most {MAX_ROWS} are allowed")
        tf = np.broadcast_to(t, shape).reshape(-1).copy()
        rf = np.broadcast_to(r, shape).reshape(-1).copy()
    keys = M.output_keys(design)
    m = model(design)
    n = tf.size
    one = 0 < n <= BLOCK  # one block: its outputs are the columns (no copy)
    cols: dict[str, np.ndarray] = {"travel_mm": tf, "rack_mm": rf, "status": np.empty(n, dtype="<U10")}
    if not one:
        for k in keys:
            cols[k] = np.empty(n)
    pts = {}
    blocks = []
    reasons: dict[str, str] = {}
    for lo in range(0, n, BLOCK):
        sl = slice(lo, min(lo + BLOCK, n))
        pose = solve_flat(m, tf[sl], rf[sl])
        met = M.compute(pose)
        cols["status"][sl] = STATUS_NAMES[pose.status_code]
        for k in keys:
            if one:
                cols[k] = met[k]
            else:
                cols[k][sl] = met[k]
        if include_points:
            for name, p in pose.points.items():
                for j, c in enumerate("xyz"):
                    pts.setdefault(f"{name}_{c}_mm", np.empty(n))[sl] = p[:, j]
        for k, why in met.reasons.items():
            reasons.setdefault(k, why)
        blocks.append((lo, pose, met))
    cols.update(pts)
    return SweepTable(design, cols, blocks, reasons)
