"""Axle sweeps into one table: every axle output and every corner output per side.

:func:`axle_sweep` solves an axle (:func:`dws_nb.axle.solve.solve_axle`) over heave, roll
and rack and tabulates :func:`dws_nb.axle.metrics.compute_axle`.  The result is an
:class:`AxleTable`, a :class:`~dws_nb.corner.sweep.SweepTable` (the same mapping of
column -> array, CSV and JSON export) whose columns are ``heave_mm``, ``roll_deg``,
``rack_mm``, ``status``, the axle outputs (CONVENTIONS.md, "Outputs (axle)"), then each
corner output of CONVENTIONS as ``<key>_left`` and ``<key>_right``, and last ``message``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._status import STATUS_NAMES
from ..corner import metrics as M
from ..corner.sweep import MAX_ROWS, SweepTable
from ..geometry import as_finite
from .metrics import axle_output_keys, compute_axle
from .model import Axle
from .solve import AxlePose, solve_axle

__all__ = ["AxleTable", "axle_sweep", "corner_columns"]

#: Rows solved per block: large grids in blocks keep the Newton's working set small.
BLOCK = 16384


class AxleTable(SweepTable):
    """Columns of one axle sweep: name -> array ``(n_rows,)``; see the module docstring.

    ``axle`` is the swept axle, ``reasons`` maps each column that is NaN on some
    assembled row to why.
    """

    def __init__(self, axle: Axle, columns: dict[str, np.ndarray], blocks: list, reasons: dict[str, str]):
        super().__init__(axle.left, columns, blocks, reasons)
        self.axle = axle

    @property
    def n_rows(self) -> int:
        return int(self._columns["heave_mm"].shape[0])

    @property
    def poses(self) -> list[AxlePose]:
        """The solved :class:`~dws_nb.axle.solve.AxlePose` of each block of rows, in order."""
        return [pose for pose, _ in self._blocks]

    def __repr__(self) -> str:
        return f"AxleTable({self.axle.name!r}, {self.n_rows} rows, {len(self)} columns)"

    def _messages(self) -> list[str]:
        out: list[str] = []
        for pose, met in self._blocks:
            for j in range(pose.status_code.shape[0]):
                out.append("; ".join(t for t in (pose.message_at(j), met.note(j)) if t))
        return out


def corner_columns(ax: Axle) -> list[tuple[str, str, str]]:
    """``(column, side, corner key)`` of the corner outputs, each key left then right."""
    keys_l, keys_r = M.output_keys(ax.left), M.output_keys(ax.right)
    keys = list(keys_l) + [k for k in keys_r if k not in keys_l]
    return [(f"{k}_{side}", side, k) for k in keys for side, ks in (("left", keys_l), ("right", keys_r)) if k in ks]


def axle_sweep(ax: Axle, heave_mm: ArrayLike = 0.0, roll_deg: ArrayLike = 0.0, rack_mm: ArrayLike = 0.0, *,
               grid: bool = True) -> AxleTable:
    """Solve ``ax`` over heave, roll and rack and tabulate every output.

    Parameters
    ----------
    ax : Axle
    heave_mm : float or 1-D sequence, mm, + = both wheels up (the mean travel).
    roll_deg : float or 1-D sequence, deg, + = left side up (ISO 8855), body relative to
        the ground of the heave-and-rack pose.
    rack_mm : float or 1-D sequence, mm, + = both ``tie_inner`` points towards +y (no
        effect on a rear axle).
        With ``grid=True`` (default) every combination is solved, rack-major then roll:
        the rows are ``len(rack_mm)`` blocks of ``len(roll_deg)`` blocks of the whole heave
        sweep.  With ``grid=False`` the three broadcast element by element, flattened.

    Returns
    -------
    AxleTable
        ``heave_mm``, ``roll_deg``, ``rack_mm``, ``status``, the axle outputs, the corner
        outputs per side, ``message``.
    """
    if not isinstance(ax, Axle):
        raise ValueError(f"ax must be a dws_nb Axle, got {type(ax).__name__}")
    h = as_finite(heave_mm, "heave_mm")
    p = as_finite(roll_deg, "roll_deg")
    r = as_finite(rack_mm, "rack_mm")
    if grid:
        for a, name in ((h, "heave_mm"), (p, "roll_deg"), (r, "rack_mm")):
            if a.ndim > 1:
                raise ValueError(f"{name} must be a number or a 1-D sequence for a grid, got shape {a.shape}")
        h, p, r = h.reshape(-1), p.reshape(-1), r.reshape(-1)
        n = h.size * p.size * r.size
        if n > MAX_ROWS:
            raise ValueError(f"the sweep would have {n} rows; at most {MAX_ROWS} are allowed")
        R, P, H = np.meshgrid(r, p, h, indexing="ij")
        h, p, r = H.reshape(-1), P.reshape(-1), R.reshape(-1)
    else:
        try:
            shape = np.broadcast_shapes(h.shape, p.shape, r.shape)
        except ValueError:
            raise ValueError(f"heave_mm {h.shape}, roll_deg {p.shape} and rack_mm {r.shape} do not broadcast") from None
        if int(np.prod(shape)) > MAX_ROWS:
            raise ValueError(f"the sweep would have {int(np.prod(shape))} rows; at most {MAX_ROWS} are allowed")
        h, p, r = (np.broadcast_to(a, shape).reshape(-1).copy() for a in (h, p, r))
    n = h.size
    keys = axle_output_keys(ax)
    ccols = corner_columns(ax)
    cols: dict[str, np.ndarray] = {"heave_mm": h, "roll_deg": p, "rack_mm": r, "status": np.empty(n, dtype="<U10")}
    for k in keys:
        cols[k] = np.empty(n)
    for c, _, _ in ccols:
        cols[c] = np.empty(n)
    blocks: list[tuple[AxlePose, object]] = []
    reasons: dict[str, str] = {}
    for lo in range(0, n, BLOCK):
        sl = slice(lo, min(lo + BLOCK, n))
        pose = solve_axle(ax, h[sl], p[sl], r[sl])
        met = compute_axle(pose)
        cols["status"][sl] = STATUS_NAMES[pose.status_code]
        for k in keys:
            cols[k][sl] = met.axle[k]
        for c, side, k in ccols:
            cols[c][sl] = getattr(met, side)[k]
        for k, why in met.reasons.items():
            reasons.setdefault(k, why)
        blocks.append((pose, met))
    return AxleTable(ax, cols, blocks, reasons)
